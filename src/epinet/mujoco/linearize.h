// Linearisations of an MJCF model about its reference configuration (qpos0, zero velocity,
// zero control), in the mapped coordinates s = [qpos_j − qpos0_j; qvel_j], input = ctrl of the
// mapped actuators (docs/method.md §6):
//   continuous  ṡ = A_c s + B_c ctrl          central differences of mj_forward's qacc
//   discrete    s⁺ = A_d s + B_d ctrl         one control period as MuJoCo steps it
//                                             (N = dt/timestep substeps, ctrl held)
//   zoh         expm(dt [[A_c, B_c], [0, 0]])  the exact sampled linear plant
//   euler       I + dt A_c, dt B_c             the paper's discretisation
#pragma once

#include <string>
#include <vector>

#include "epinet/models/linear_model.h"
#include "epinet/mujoco/model.h"
#include "epinet/mujoco/operating_point.h"

namespace epinet {

// Central-difference step: the truncation error is O(eps² ‖f'''‖) and the round-off
// O(u_mach ‖f‖ / eps), both below 1e-9 for the paper's plants at eps = 1e-6.
constexpr double kLinearizeEps = 1e-6;

// @throws std::invalid_argument if eps ≤ 0.
// `op` (optional): linearise about its (qpos, zero velocity, ctrl) instead of qpos0 and zero control.
ContinuousPlant LinearizeContinuous(const mjModel* m, const JointMapping& map, double eps = kLinearizeEps,
                                    const OperatingPoint* op = nullptr);

// @throws ConfigError if the timestep does not divide dt.
DiscretePlant LinearizeDiscrete(const mjModel* m, const JointMapping& map, double dt, double eps = kLinearizeEps,
                                const OperatingPoint* op = nullptr);

struct MujocoLinearization {
  double dt = 0.1;
  int substeps = 0;
  double eps = kLinearizeEps;
  ContinuousPlant continuous;  // A_c, B_c
  DiscretePlant mujoco;        // A_d_mujoco, B_d_mujoco
  DiscretePlant zoh;           // A_d_zoh, B_d_zoh
  DiscretePlant euler;         // A_d_euler, B_d_euler
};

// All four maps.  @throws ConfigError if the timestep does not divide dt.
MujocoLinearization Linearize(const mjModel* m, const JointMapping& map, double dt, double eps = kLinearizeEps,
                              const OperatingPoint* op = nullptr);

// ‖X − Y‖_F / ‖Y‖_F of the stacked [A B] of two discrete maps.
double RelativeDifference(const DiscretePlant& X, const DiscretePlant& Y);

}  // namespace epinet
