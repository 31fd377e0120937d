// What the generic MJCF plant derives from its model before learning (docs/method.md §9): the
// joints the mapped actuators can reach, the control period and the exploration variance. Each
// derivation reports its value and its reason (result.json "derived", the summary).
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "epinet/models/linear_model.h"
#include "epinet/mujoco/model.h"
#include "epinet/mujoco/operating_point.h"

namespace epinet {

// ---- reachable joints (PBH test) ---------------------------------------------------------------
// A mode λ of the continuous linearisation (A_c, B_c) is uncontrollable when
//   σ_min([A_c − λI, B_c]) ≤ kPbhTol · max(1, ‖[A_c B_c]‖_max)      (Popov–Belevitch–Hautus),
// and its joints are those carrying its left eigenvector w (wᴴ A_c = λ wᴴ, wᴴ B_c = 0) above
// kPbhTol·‖w‖ on their qpos or qvel coordinate.
constexpr double kPbhTol = 1e-7;

struct UncontrollableMode {
  std::complex<double> lambda;  // continuous eigenvalue (1/s)
  std::vector<int> joints;      // indices into the mapping
};

struct ReachCheck {
  std::vector<UncontrollableMode> modes;
  // Mapped joints (indices) that can leave the state exactly: every uncontrollable mode lives on
  // them, nothing of the rest drives them (A_c[them, rest] = 0, B_c[them] = 0), and the rest is
  // controllable. Empty if there is no uncontrollable mode or they cannot leave exactly.
  std::vector<int> separable;
  bool ok() const { return modes.empty(); }
};

ReachCheck CheckReachable(const ContinuousPlant& lin);

// ---- control period ---------------------------------------------------------------------------
// The open-loop growth per control period the learner starts from (W0 = 0, discount annealing)
// is at most kMaxPeriodGrowth: dt is the largest whole number of model timesteps, at most
// kDefaultDt, with exp(dt · max Re λ(A_c)) ≤ kMaxPeriodGrowth (a rate below 1e-9 1/s counts as
// no growth).
constexpr double kMaxPeriodGrowth = 1.5;
constexpr double kDefaultDt = 0.1;

struct PeriodChoice {
  double dt = kDefaultDt;
  double rate = 0.0;    // max Re λ(A_c) (1/s)
  double growth = 1.0;  // exp(rate · dt)
  std::string reason;
};

// @throws ConfigError if even one timestep grows by more than kMaxPeriodGrowth (with the timestep
//         that would do).
PeriodChoice ChooseControlPeriod(const ContinuousPlant& lin, double timestep);

// ---- exploration ------------------------------------------------------------------------------
// σ² such that the exploration alone keeps every mapped joint's excursion at its initial spread:
// with W* the discounted optimum of the augmented linearisation (A, B) (readout b) and
// Σ = Σ_k γ^k (A + BW*)^k B Bᵀ (A + BW*)ᵀ^k (the discounted closed-loop response to unit noise),
//   σ² = min( min_i s_i² / Σ_ii  over the mapped qpos i,
//             min_j (kCtrlFraction · h_j)² / (b Σ_x bᵀ)_jj over the limited actuators j ),
// h_j the distance from ctrl*_j to the nearer end of its ctrlrange.
constexpr double kCtrlFraction = 1e-3;

struct ExplorationChoice {
  double sigma2 = 0.0;
  std::string reason;
};

// @throws ConfigError if the augmented linearisation has no discounted optimum.
ExplorationChoice ChooseExploration(const DiscretePlant& reference, const Eigen::MatrixXd& b, double dt,
                                    const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R, double gamma,
                                    const std::vector<double>& spread, const mjModel* m, const JointMapping& map,
                                    const OperatingPoint& op);

}  // namespace epinet
