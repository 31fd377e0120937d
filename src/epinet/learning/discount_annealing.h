// Discount annealing: learn a stabilising policy from any W0 (e.g. W0 = 0 on the open-loop
// unstable cart-pole) and recover from lesions that make the policy in use inadmissible,
// model-free (Perdomo, Umenberger & Simchowitz, "Stabilizing dynamical systems via policy
// gradient methods", NeurIPS 2021, with least-squares policy iteration as the inner solver).
//
// Algorithm 1 needs sqrt(γ) ρ(A + B W0) < 1 (docs/method.md §2). Annealing instead
//   1. measures the growth rate g of W's closed loop from short noise-free rollouts from D,
//      g = (S_L / S_h)^{1/(2(L−h))}, S_t = Σ_rollouts ‖Ω_t‖², h = L/2 (the late window skips
//      the transient), and picks γ_j = min(γ_target, (margin/g)²) so that sqrt(γ_j) g ≤ margin;
//   2. learns that discounted problem's optimum by policy iteration whose every regression
//      uses T samples gathered in rollouts of L_j steps (g^{L_j} ≤ rollout_growth) with resets
//      from D, all rollouts of the iteration regressed together;
//   3. certifies each learned Q-function from the data (CertifyFromQFunction: P ≻ 0); on a
//      failed certificate it lowers γ and continues from the same W;
//   4. at a stage's fixed point raises γ from the new policy's measured growth rate (and at
//      least to the data certificate's bound), until γ_target; then continues as
//      Algorithm 1 (episodes of T steps) to the stop rule. Where the margin rule would not
//      raise γ (the discounted optimum leaves an open-loop mode with γ|λ|² just below 1 nearly
//      alone, so g stays near 1/sqrt(γ)), γ moves half-way to the measured bound 1/g² (the
//      adaptive step); an adaptive step whose first regression fails retreats to the certified
//      γ it came from and steps again with half the fraction (docs/method.md §9).
// Recovery: with `recover` on, an Algorithm-1 episode whose state grows past
// detect_growth × the size of D, or a regression whose certificate fails, sends the learner
// back to step 1 from the current W. Everything goes through the Plant interface.
#pragma once

#include "epinet/learning/learn_result.h"
#include "epinet/learning/transitions.h"

namespace epinet {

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
  // When the margin rule would not raise γ at a stage's fixed point, γ moves this fraction of
  // the way to the measured admissibility bound 1/g² instead (the adaptive step).
  double bound_step = 0.5;
  int max_stages = 40;       // γ stages before giving up (status max_iter)
  int growth_rollouts = 4;   // noise-free rollouts from D per growth-rate measurement
  int growth_length = 60;    // their length (each stops early once ‖Ω‖ has grown 1e6-fold)
  // Detection of an inadmissible policy during Algorithm-1 episodes: the episode is cut when
  // ‖Ω_t‖ exceeds detect_growth × the RMS size of D (or ‖Ω_0‖ if larger).
  double detect_growth = 1e4;
};

struct GrowthEstimate {
  double rate = 0.0;  // g, per control step
  int steps = 0;      // environment steps used
  int window = 0;     // rollout length actually observed (≤ requested)
};
// Noise-free rollouts u = W Ω from `rollouts` fresh Ω_0 ~ D, each of at most `length` steps
// (stopped early at divergence_bound / fell or when ‖Ω‖ grows by 1e6).
GrowthEstimate MeasureGrowthRate(Plant& plant, const InitialStateDistribution& D, const Eigen::MatrixXd& W,
                                 int length, int rollouts, const PolicyIterationSettings& ps, Rng& rng);

// γ_j = min(γ_target, (margin / g)²); g ≤ 1 (a decaying closed loop) gives γ_target.
double DiscountFromGrowth(double g, double margin, double gamma_target);

// Rollout length L with g^L ≤ growth, clamped to [min(5, max_length), max_length].
int RolloutLengthFromGrowth(double g, double growth, int max_length);

// Discount annealing from W0 (see above). If `start_at_target`, it starts as Algorithm 1 at
// γ_target and anneals only after a detected inadmissibility (strategy "paper" + recover).
// Stop rule and lesion schedule as RunPolicyIteration; ps.max_iter bounds the iterations of
// each γ stage. IterationRecord.gamma is the stage's discount, .samples every environment
// step of the iteration (growth-rate rollouts and cut episodes included).
// @throws std::invalid_argument on inconsistent shapes or settings.
LearnResult RunDiscountAnnealing(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                                 const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps,
                                 const AnnealSettings& as, bool recover, bool start_at_target, Rng& rng);

}  // namespace epinet
