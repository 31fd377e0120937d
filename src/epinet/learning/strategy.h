// Learner strategies beyond the paper's Algorithm 1, and the dispatcher `epinet learn` uses.
//
//   "paper"  — Algorithm 1 unchanged (RunPolicyIteration, docs/method.md §2);
//   "anneal" — discount annealing from any W0 (discount_annealing.h), with lesion recovery;
//   "reuse"  — off-policy (LSPI-style) evaluation on every transition seen so far
//              (sample_reuse.h).
// With "paper" and `recover` on, Algorithm 1 runs unchanged until the data show that the
// policy in use has become inadmissible; it then falls back to discount annealing.
#pragma once

#include <optional>
#include <string>

#include "epinet/core/cost.h"
#include "epinet/core/initial_state.h"
#include "epinet/core/plant.h"
#include "epinet/learning/discount_annealing.h"
#include "epinet/learning/learn_result.h"
#include "epinet/learning/sample_reuse.h"

namespace epinet {

enum class Strategy { kPaper, kAnneal, kReuse };
const char* ToString(Strategy s);
// @throws std::invalid_argument for an unknown name.
Strategy ParseStrategy(const std::string& name);

struct StrategySettings {
  Strategy kind = Strategy::kPaper;
  std::optional<bool> recover;  // unset: on for "anneal", off otherwise
  AnnealSettings anneal;
  ReuseSettings reuse;
  bool recover_enabled() const { return recover.value_or(kind == Strategy::kAnneal); }
};

// Runs the chosen strategy. "paper" without recovery calls RunPolicyIteration with exactly
// the same arguments (bit-identical to Algorithm 1).  @throws std::invalid_argument on
// inconsistent shapes or settings (e.g. "reuse" with recovery, which is not offered).
LearnResult RunStrategy(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                        const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps,
                        const StrategySettings& strategy, Rng& rng);

}  // namespace epinet
