// A control problem: plant model, readout b, cost, discount, initial-state distribution D and
// the task check (docs/method.md §3, §4, §9), built from resolved settings by the plant's spec.
#pragma once

#include <memory>
#include <vector>

#include "epinet/core/initial_state.h"
#include "epinet/core/plant.h"
#include "epinet/models/linear_model.h"
#include "epinet/plants/plant_spec.h"
#include "epinet/setup/settings.h"

namespace epinet {

struct Problem {
  Settings settings;  // resolved
  const PlantSpec* spec = nullptr;  // the plant (registry), never null once built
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

  const PlantSpec& plant() const { return *spec; }
  // Augmented (A, B) of the paper's Euler model / of the reference map, lesioned as given.
  AugmentedSystem PaperSystem(const std::vector<int>& lesion = {}) const;
  AugmentedSystem ReferenceSystem(const std::vector<int>& lesion = {}) const;
};

// The readout b (a × n, entries U(0, 1), row by row): the first draws of a run's generator.
Eigen::MatrixXd DrawReadout(int a, int n, Rng& rng);

// Draws b from `rng` (U(0, 1), row by row) and assembles the problem; the learner continues
// with the same generator.  @throws ConfigError if W0 cannot be built (e.g. a DARE failure).
Problem BuildProblem(const Settings& resolved, Rng& rng);

// (Re)builds problem.W0 from settings.W0 for the problem's paper map and b ("zero", "nominal",
// "paper" or the given matrix); BuildProblem calls it, and a backend that changes the paper
// model calls it again.  @throws ConfigError (e.g. a DARE failure).
void BuildInitialPolicy(Problem& problem);

struct TaskOutcome {
  bool success = false;
  double final_error = 0.0;        // the plant's final error (point mass: |p_T − p|; cart-pole: |θ_T| deg)
  double max_abs_theta_deg = 0.0;  // the largest |hinge| (deg) along the episode, where the plant has hinges
  double cost = 0.0;               // Σ c_t of the noise-free episode
  bool diverged = false;
  bool fell = false;               // a hinge beyond fall_angle
  long limit_steps = 0;            // control steps with a clamped control or an active limit
  std::vector<Eigen::VectorXd> trajectory;  // Ω_0 … Ω_T
};

// The task's start state (the plant's TaskStart at its default amplitude, or at `amplitude`).
Eigen::VectorXd TaskInitialState(const Problem& problem, std::optional<double> amplitude = std::nullopt);

// The task's noise-free episode u = W Ω from Ω0 for `steps` control steps (RunClosedLoop with the
// problem's cost and divergence bound): trajectory (every state reached before a divergence),
// cost and diverged are filled; the plant's spec judges the rest.
TaskOutcome RunTaskEpisode(const Problem& problem, Plant& plant, const Eigen::MatrixXd& W,
                           const Eigen::VectorXd& Omega0, int steps);

// The plant's task check of W: its noise-free episode from the task start (at `amplitude`, where
// the plant has one, instead of the task's own), judged.
TaskOutcome RunTaskCheck(const Problem& problem, Plant& plant, const Eigen::MatrixXd& W,
                         std::optional<double> amplitude = std::nullopt);

// The linear plant of the problem's paper model.
std::unique_ptr<Plant> MakeLinearPlant(const Problem& problem);

}  // namespace epinet
