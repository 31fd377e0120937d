// Learner strategies beyond the paper's Algorithm 1, and the dispatcher `epinet learn` uses.
//
//   "paper"  — Algorithm 1 unchanged (RunPolicyIteration, SPEC §2);
//   "anneal" — discount annealing from any W0 (discount_annealing.h), with lesion recovery;
//   "reuse"  — off-policy (LSPI-style) evaluation on every transition seen so far
//              (sample_reuse.h).
// With "paper" and `recover` on, Algorithm 1 runs unchanged until the data show that the
// policy in use has become inadmissible; it then falls back to discount annealing.
#pragma once

#include <optional>
#include <string>

#include "initial_state.h"
#include "linear_model.h"
#include "plant.h"
#include "policy_iteration.h"

namespace epinet {

enum class Strategy { kPaper, kAnneal, kReuse };
const char* ToString(Strategy s);
// @throws std::invalid_argument for an unknown name.
Strategy ParseStrategy(const std::string& name);

// Discount annealing (Perdomo, Umenberger & Simchowitz, NeurIPS 2021), model-free.
struct AnnealSettings {
  // Longest rollout while γ is below the target; the length actually used is chosen from the
  // measured growth rate g of the policy so that a rollout grows by at most `rollout_growth`
  // (g^L ≤ rollout_growth), and never below min(5, rollout_length).
  int rollout_length = 20;
  double rollout_growth = 10.0;
  // The discount is raised to γ = min(γ_target, (margin / g)²): sqrt(γ) g ≤ margin < 1.
  double margin = 0.95;
  // First discount; 0 = chosen from the growth rate of W0's noise-free rollouts.
  double gamma0 = 0.0;
  int max_stages = 40;       // γ stages before giving up (status max_iter)
  int growth_rollouts = 4;   // noise-free rollouts from D per growth-rate measurement
  int growth_length = 60;    // their length (each stops early once ‖Ω‖ has grown 1e6-fold)
  // Detection of an inadmissible policy during Algorithm-1 episodes: the episode is cut when
  // ‖Ω_t‖ exceeds detect_growth × the RMS size of D (or ‖Ω_0‖ if larger).
  double detect_growth = 1e4;
};

// Sample reuse (Lagoudakis & Parr 2003, LSPI with exact Q-features).
struct ReuseSettings {
  int batch = 1;           // episodes collected with W0 before the first regression
  int episode_length = 0;  // steps per episode; 0 = T
  // A new on-policy episode is added when the stop rule has not been met and ‖ΔH‖ stopped
  // shrinking (ratio to the previous step above this), or the regression is rank deficient.
  double stall_ratio = 0.5;
  int max_episodes = 20;   // cap on stored episodes
};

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
