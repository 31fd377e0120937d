// Test helper: the problem of a paper plant at the paper's settings, and its optimum W*.
#pragma once

#include <string>

#include "epinet/known_model/lqr.h"
#include "epinet/plants/problem.h"
#include "support/settings.h"

namespace epinet::testing {

// The problem of `plant` at its defaults (the readout from the default seed).
inline Problem PaperProblem(const std::string& plant) {
  Config c;
  c.Set("plant", plant);
  Rng rng(c.values.seed);
  return BuildProblem(Resolved(c), rng);
}

// W* of the problem's paper model.
inline Eigen::MatrixXd OptimalW(const Problem& pr) {
  const AugmentedSystem sys = pr.PaperSystem();
  return DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, pr.settings.gamma).W;
}

}  // namespace epinet::testing
