// `epinet linearize`: MuJoCo's linearisations of a model next to the paper's equations
// (docs/method.md §6), as JSON and as a small table.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "epinet/mujoco/linearize.h"
#include "epinet/mujoco/physics.h"

namespace epinet {

struct LinearizeReport {
  std::string model_path;
  std::string structure;  // "cartpole", "pointmass" or "" (no paper equations to compare)
  JointMapping map;
  double timestep = 0.0;
  MujocoLinearization L;
  // Only for a recognised structure: the paper's equations from the read-out parameters.
  std::optional<ContinuousPlant> paper_continuous;
  nlohmann::json readout;  // the read-out parameters
  std::string unmodelled;  // dynamics the paper's equations lack ("" if none)
  OperatingPoint op;       // the linearisation's reference: the equilibrium nearest the given pose
  // Axis-sign convention under which the paper's equations are compared (+1/−1 on the hinge
  // coordinate and on the input): a hinge axis or a gear of the opposite sign flips them.
  int hinge_sign = 1, input_sign = 1;
};

// @throws ConfigError for a missing/rejected model, a bad mapping or a timestep that does not divide dt.
// The reference is the keyframe `keyframe` ("" = qpos0, zero control), refined to the nearest
// equilibrium (operating_point.h); ConfigError if there is none nearby.
LinearizeReport RunLinearize(const std::string& model_path, const std::vector<std::string>& joints,
                             const std::vector<std::string>& actuators, double dt, double eps = kLinearizeEps,
                             const std::string& keyframe = "");

// A_c, B_c, A_d_mujoco, B_d_mujoco, A_d_zoh, B_d_zoh, A_d_euler, B_d_euler, the relative
// differences between the discrete maps and, for a recognised structure, the paper side.
nlohmann::json LinearizeReportJson(const LinearizeReport& r);
std::string LinearizeReportTable(const LinearizeReport& r);

}  // namespace epinet
