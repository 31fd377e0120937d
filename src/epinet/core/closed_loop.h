// The noise-free closed loop u_t = W Ω_t on a plant (docs/method.md §2), the one episode that the
// task checks, the studies, the renderer and the Python module run:
//   Ω_{t+1} = plant.Step(W Ω_t),  t = 0 … steps−1,  c_t = Ω_t'QΩ_t + u_t'Ru_t.
// It ends early when Ω_{t+1} is non-finite or beyond the divergence bound (diverged; that state
// is not observed) or when the stop rule says so after observing a state (e.g. a fall).
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <limits>

#include "epinet/core/cost.h"
#include "epinet/core/plant.h"

namespace epinet {

struct ClosedLoopOptions {
  int steps = 0;
  const CostWeights* cost = nullptr;  // Σ c_t is accumulated when given
  double divergence_bound = std::numeric_limits<double>::infinity();
  // Called with (t, Ω_t) for the start (t = 0) and after every step that did not diverge.
  std::function<void(int, const Eigen::VectorXd&)> observe;
  // Asked after each observed step (not at the start): true ends the episode there.
  std::function<bool(const Eigen::VectorXd&)> stop;
};

struct ClosedLoopResult {
  bool diverged = false;  // Ω became non-finite or passed the bound
  bool stopped = false;   // the stop rule ended it
  int steps = 0;          // control steps taken (a diverging one included)
  double cost = 0.0;      // Σ c_t over the steps taken (with ClosedLoopOptions::cost)
  Eigen::VectorXd Omega;  // the last state reached (the diverging one, if it diverged)
};

// Resets the plant to Ω0 and runs the loop.  @throws std::invalid_argument on shapes (as the plant).
ClosedLoopResult RunClosedLoop(Plant& plant, const Eigen::MatrixXd& W, const Eigen::VectorXd& Omega0,
                               const ClosedLoopOptions& options);

}  // namespace epinet
