// Sample reuse: least-squares policy iteration that evaluates every new policy W_k on all
// transitions collected so far (Lagoudakis & Parr, "Least-squares policy iteration", JMLR 2003).
//
// The plant is deterministic, so the Bellman identity
//   φ([Ω_t; u_t])'θ_W − γ φ([Ω_{t+1}; W Ω_{t+1}])'θ_W = c_t
// holds on every recorded transition for every policy W, whichever policy (and noise) produced
// it: only the next-state term is recomputed for W_k. One well-excited batch of ≥ p samples
// therefore identifies H_{W_k} for every k, and policy iteration runs to the fixed point on it.
// New on-policy episodes (u = W_k Ω + ε) are added only when the regression is rank deficient
// or ‖H_k − H_{k−1}‖ stops shrinking before the stop rule is met (excitation or round-off limit).
#pragma once

#include "epinet/learning/learn_result.h"
#include "epinet/learning/transitions.h"

namespace epinet {

// Sample reuse (Lagoudakis & Parr 2003, LSPI with exact Q-features).
struct ReuseSettings {
  int batch = 1;           // episodes collected with W0 before the first regression
  int episode_length = 0;  // steps per episode; 0 = T
  // A new on-policy episode is added when the stop rule has not been met and ‖ΔH‖ stopped
  // shrinking (ratio to the previous step above this), or the regression is rank deficient.
  double stall_ratio = 0.5;
  int max_episodes = 20;   // cap on stored episodes
};

// Stop rule and lesion schedule as RunPolicyIteration (after a lesion the stored transitions of
// the intact plant are dropped: they no longer satisfy the plant's Bellman identity).
// IterationRecord.samples counts the environment steps collected in that iteration (0 for a
// pure re-evaluation). @throws std::invalid_argument on inconsistent shapes or settings.
LearnResult RunSampleReuse(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                           const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps,
                           const ReuseSettings& rs, Rng& rng);

}  // namespace epinet
