// Recorded transitions (Ω_t, u_t, c_t, Ω_{t+1}) and the policy evaluation the strategies share:
// the Bellman regression of docs/method.md §2 rebuilt for any policy W and discount γ,
//   Φ_t = φ([Ω_t; u_t]) − γ φ([Ω_{t+1}; W Ω_{t+1}]),   Φ_t' θ ≈ c_t,
// which holds exactly on every sample of a deterministic plant whatever policy produced it
// (off-policy evaluation, Lagoudakis & Parr 2003). Model-free: only data and the cost weights.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <string>

#include "epinet/core/cost.h"
#include "epinet/core/initial_state.h"
#include "epinet/core/plant.h"
#include "epinet/learning/learn_result.h"

namespace epinet {

class TransitionBuffer {
 public:
  TransitionBuffer(int state_dim, int input_dim);
  void Clear() { size_ = 0; }
  void Add(const Eigen::VectorXd& Omega, const Eigen::VectorXd& u, double c, const Eigen::VectorXd& next);
  int size() const { return size_; }
  int state_dim() const { return ns_; }
  int input_dim() const { return n_; }
  // Columns are samples.
  Eigen::Ref<const Eigen::MatrixXd> Z() const { return Z_.leftCols(size_); }           // (n'+n) × size
  Eigen::Ref<const Eigen::MatrixXd> Next() const { return next_.leftCols(size_); }     // n' × size
  Eigen::Ref<const Eigen::VectorXd> cost() const { return c_.head(size_); }            // size

 private:
  void Grow(int capacity);
  int ns_, n_, size_ = 0;
  Eigen::MatrixXd Z_, next_;
  Eigen::VectorXd c_;
};

// Φ (size × p) of the buffer for the policy W at discount γ.
void BuildBellmanRegression(const TransitionBuffer& buf, const Eigen::MatrixXd& W, double gamma,
                            Eigen::MatrixXd& Phi);

struct Evaluation {
  LstsqResult ls;
  Eigen::MatrixXd H;       // learned Q-function of W at γ (empty if rank deficient)
};
Evaluation EvaluatePolicy(const TransitionBuffer& buf, const Eigen::MatrixXd& W, double gamma,
                          LstsqSolver solver);

// Data certificate of admissibility. With H the exact Q-function of W at γ, the value matrix
// P = [I; W]' H [I; W] solves P = Qbar + γ M'PM (M the closed loop, Qbar = Q + W'RW), so by
// Lyapunov's theorem P ≻ 0 (and Qbar ⪰ 0 observable) ⇔ sqrt(γ) ρ(M) < 1. Moreover
// γ M'PM = P − Qbar ⪯ (1 − λ) P with λ = λ_min(P^{-1/2} Qbar P^{-1/2}), so W stays admissible
// for every γ' < γ / (1 − λ) (the step of Perdomo et al. 2021).
struct AdmissibilityCertificate {
  bool admissible = false;   // H22 ≻ 0 and P ≻ 0
  double gamma_bound = 0.0;  // γ / (1 − λ): certified up to (not including) this discount
  std::string reason;        // why not, for messages
};
AdmissibilityCertificate CertifyFromQFunction(const Eigen::MatrixXd& H, const Eigen::MatrixXd& W,
                                              const CostWeights& cost, double gamma);

// Rollouts from fresh Ω_0 ~ D with u_t = W Ω_t + ε_t, ε_t ~ N(0, σ² I), appended to `buf`.
struct RolloutRequest {
  int length = 0;          // steps per rollout
  int total_steps = 0;     // stop once this many transitions were recorded
  double sigma2 = 0.0;
  double divergence_bound = 1e8;
  double growth_cut = 0.0;  // > 0: a rollout whose ‖Ω‖ exceeds growth_cut × scale is cut
  double scale = 1.0;       // reference size for growth_cut
  bool cut_is_fatal = false;  // stop all rollouts at the first cut
  std::function<bool(const Eigen::VectorXd&)> fell;
};
struct RolloutOutcome {
  int steps = 0;     // environment steps taken (including a cut transition, not recorded)
  int rollouts = 0;
  int cuts = 0;      // rollouts cut by growth_cut / divergence / fell
  double cost = 0.0; // Σ c_t of the recorded transitions
  bool grew = false; // a rollout exceeded growth_cut or the divergence bound
  std::string message;
};
// A request for total_steps transitions in rollouts of `length` steps with the exploration
// noise, divergence bound and task check of ps (no growth cut, cuts not fatal).
RolloutRequest RolloutRequestFor(const PolicyIterationSettings& ps, int length, int total_steps);
RolloutOutcome CollectRollouts(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                               const Eigen::MatrixXd& W, const RolloutRequest& req, Rng& rng,
                               TransitionBuffer& buf);

// RMS size of Ω_0 ~ D, sqrt(tr E[Ω_0 Ω_0']).
double InitialStateScale(const InitialStateDistribution& D);

}  // namespace epinet
