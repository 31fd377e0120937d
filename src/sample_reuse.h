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

#include "strategy.h"
#include "transitions.h"

namespace epinet {

// Stop rule and lesion schedule as RunPolicyIteration (after a lesion the stored transitions of
// the intact plant are dropped: they no longer satisfy the plant's Bellman identity).
// IterationRecord.samples counts the environment steps collected in that iteration (0 for a
// pure re-evaluation). @throws std::invalid_argument on inconsistent shapes or settings.
LearnResult RunSampleReuse(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                           const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps,
                           const ReuseSettings& rs, Rng& rng);

}  // namespace epinet
