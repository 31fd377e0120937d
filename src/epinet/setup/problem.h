// A control problem: plant model, readout b, cost, discount, initial-state distribution D and
// the task check (docs/method.md §3, §4). Built from resolved Settings.
#pragma once

#include <memory>
#include <vector>

#include "epinet/setup/settings.h"
#include "epinet/core/initial_state.h"
#include "epinet/models/linear_model.h"
#include "epinet/core/plant.h"

namespace epinet {

struct Problem {
  Settings settings;  // resolved
  int m = 2;
  int n = 0;
  Eigen::MatrixXd b;           // a × n readout, entries U(0, 1) from the run's seed
  ContinuousPlant continuous;  // the paper's linearised plant
  DiscretePlant paper;         // its forward-Euler map (the paper's model)
  DiscretePlant reference;     // the map W* is computed for (= paper on the linear backend)
  std::string reference_name = "paper_euler";
  CostWeights cost;
  InitialStateDistribution D;
  Eigen::MatrixXd W0;  // n × n'
  nlohmann::json backend_info;  // what the backend used (MuJoCo: model, mapping, substeps…); null on linear

  // Augmented (A, B) of the paper's Euler model / of the reference map, lesioned as given.
  AugmentedSystem PaperSystem(const std::vector<int>& lesion = {}) const;
  AugmentedSystem ReferenceSystem(const std::vector<int>& lesion = {}) const;
};

// Draws b from `rng` (U(0, 1), row by row) and assembles the problem; the learner continues
// with the same generator.  @throws ConfigError if W0 cannot be built (e.g. a DARE failure).
Problem BuildProblem(const Settings& resolved, Rng& rng);

// (Re)builds problem.W0 from settings.W0 for the problem's paper map and b ("zero", "nominal",
// "paper" or the given matrix); BuildProblem calls it, and a backend that changes the paper
// model calls it again.  @throws ConfigError (e.g. a DARE failure).
void BuildInitialPolicy(Problem& problem);

// The cart-pole's default start (docs/method.md §4): the discounted-LQR gain of the nominal model
// NominalCartPole(params) with the true readout b.
Eigen::MatrixXd NominalCartPoleW0(const Settings& s, const Eigen::MatrixXd& b);

// The task checks (docs/method.md §3, §4): the point mass ends within kPointMassTaskTolerance of
// |p_T| from its target; the cart-pole, from 5°, stays within kCartPoleMaxAngleDeg and ends
// within kCartPoleFinalAngleDeg.
inline constexpr double kPointMassTaskTolerance = 0.05;
inline constexpr double kCartPoleMaxAngleDeg = 10.0;
inline constexpr double kCartPoleFinalAngleDeg = 0.5;
// kPointMassTaskTolerance · |p_T|, the point mass's final-distance bound.
inline double PointMassTaskBound(const Settings& s) { return kPointMassTaskTolerance * s.target.norm(); }

struct TaskOutcome {
  bool success = false;
  double final_error = 0.0;        // point mass: |p_T − p|; cart-pole: |θ_T| in degrees
  double max_abs_theta_deg = 0.0;  // cart-pole only
  double cost = 0.0;               // Σ c_t of the noise-free episode
  bool diverged = false;
  // Generic MJCF plant (docs/method.md §9): final_error is ‖Ψ_T ./ s‖ / ‖Ψ_0 ./ s‖ (s the
  // initial spread), max_abs_theta_deg the largest hinge deviation; plus:
  bool fell = false;        // a hinge beyond fall_angle
  long limit_steps = 0;     // control steps with a clamped control or an active limit
  std::vector<Eigen::VectorXd> trajectory;  // Ω_0 … Ω_T
};

// Generic task: success if the final relative error ≤ kMjcfTaskFinalFraction, no limit was hit
// and no hinge passed fall_angle.
// It runs max(T, kMjcfTaskSteps) control steps (slow closed-loop modes of weakly actuated models
// need more than one learning episode to decay 100-fold).
inline constexpr double kMjcfTaskFinalFraction = 0.01;
inline constexpr int kMjcfTaskSteps = 2000;

// The task's start state: point mass Ω0 = [−p_T, 0, 0]; cart-pole θ0 = 5°, the rest 0; generic
// MJCF plant Ψ0 = the initial spread of every mapped joint (the corner of D), the rest 0.
Eigen::VectorXd TaskInitialState(const Problem& problem, double theta0_deg = 5.0);

// Noise-free episode of T steps with u = W Ω from the task start, judged by the task check of
// docs/method.md §3, §4: point mass |p_T − p| ≤ 5 % |p_T|; cart-pole |θ| ≤ 10° throughout and
// |θ_T| ≤ 0.5°.
TaskOutcome RunTaskCheck(const Problem& problem, Plant& plant, const Eigen::MatrixXd& W,
                         double theta0_deg = 5.0);

// The linear plant of the problem's paper model.
std::unique_ptr<Plant> MakeLinearPlant(const Problem& problem);

}  // namespace epinet
