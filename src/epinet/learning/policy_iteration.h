// Algorithm 1 of Mallik & Ching: episodic least-squares policy iteration on a quadratic
// Q-function (docs/method.md §2). Model-free: it sees only the plant's transitions and the cost.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "epinet/core/cost.h"
#include "epinet/core/initial_state.h"
#include "epinet/core/plant.h"
#include "epinet/learning/learn_result.h"

namespace epinet {

// One episode of T steps with u_t = W Ω_t + ε_t recorded as a Bellman regression
// Φ_t = φ([Ω_t; u_t]) − γ φ([Ω_{t+1}; W Ω_{t+1}]),  y_t = c_t = Ω_t'QΩ_t + u_t'Ru_t.
struct EpisodeData {
  Eigen::MatrixXd Phi;  // T × p, p = (n'+n)(n'+n+1)/2
  Eigen::VectorXd y;    // T
  double cost = 0.0;
  int steps = 0;        // steps completed (< T if the episode was cut short)
  LearnStatus status = LearnStatus::kConverged;  // kDiverged / kFell if cut short
  std::string message;
  // The visited z_t = (Ω_t, u_t) and z'_t = (Ω_{t+1}, W Ω_{t+1}), one row per step (T × N):
  // Φ is assembled from them column by column once the episode is over.
  Eigen::MatrixXd Z, Z_next;
};
void CollectEpisode(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                    const Eigen::MatrixXd& W, const PolicyIterationSettings& s, Rng& rng,
                    EpisodeData& data);

// Algorithm 1 from W0.  @throws std::invalid_argument on inconsistent shapes or settings.
LearnResult RunPolicyIteration(Plant& plant, const CostWeights& cost,
                               const InitialStateDistribution& D, const Eigen::MatrixXd& W0,
                               const PolicyIterationSettings& s, Rng& rng);

}  // namespace epinet
