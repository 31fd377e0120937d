// The nonlinear-vs-linearised gap of a generic MJCF model by joint perturbation (`epinet gap
// --plant mjcf --model FILE`, docs/method.md §9). W* of MuJoCo's discrete linearisation at the
// operating point is run noise-free from a perturbation δ of one mapped joint (default: the first
// hinge, else the first joint), δ ∈ {step, 2 step, …, max}, on MuJoCo and on the linearisation.
// "Returns" = the final |Ψ| within the plant's return fraction (1 %) of δ with no limit hit, no
// hinge past fall_angle and no divergence (the generic task check); the basin on a plant is the
// largest grid δ such that every start up to it returns.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "epinet/setup/settings.h"

namespace epinet {

struct JointGapSettings {
  std::string joint;   // "" = the first mapped hinge, else the first mapped joint
  double max = 0.0;    // largest δ (deg for a hinge, m for a slide); 0 = 60 deg / 0.5 m
  int points = 60;     // grid points
};

struct JointGapRow {
  double delta = 0.0;  // deg or m
  std::string plant;   // "mujoco" or "linearised"
  bool returned = false;
  double final_rel = 0.0;  // final ‖Ψ‖ / δ
  double max_abs_dev = 0.0;  // largest |Ψ_j| along the episode (deg or m)
  long limit_steps = 0;
  // What ended the episode early: "" (ran its steps), "fall" (the fall rule, MuJoCo only) or
  // "divergence"; final_rel and max_abs_dev are then inf.
  std::string stopped_by;
};

struct JointGapResult {
  std::string joint, unit;
  std::vector<JointGapRow> rows;
  nlohmann::json summary;  // gap.json
};

// @throws ConfigError for a bad config, model, joint or grid.
JointGapResult RunJointGap(const Config& base, const JointGapSettings& g);
// gap.csv and gap.json into dir (created), each atomically.
void WriteJointGapOutputs(const std::string& dir, const JointGapResult& r);
std::string JointGapSummary(const JointGapResult& r);

}  // namespace epinet
