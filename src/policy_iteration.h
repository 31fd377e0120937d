// Algorithm 1 of Mallik & Ching: episodic least-squares policy iteration on a quadratic
// Q-function (SPEC §2). Model-free: it sees only the plant's transitions and the cost.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "initial_state.h"
#include "linear_model.h"
#include "plant.h"

namespace epinet {

enum class LearnStatus { kConverged, kMaxIter, kDiverged, kRankDeficient, kFell };
const char* ToString(LearnStatus s);

// How the regression Φθ ≈ c is solved.
//  kQR:      Householder QR (blocked, fast) of the column-equilibrated Φ, rank checked on diag(R);
//  kColPivQR: column-pivoting (rank-revealing) Householder QR;
//  kNormal:  normal equations (squares cond(Φ); for comparison only).
enum class LstsqSolver { kQR, kColPivQR, kNormal };
const char* ToString(LstsqSolver s);
// @throws std::invalid_argument for an unknown name.
LstsqSolver ParseLstsqSolver(const std::string& name);

// Zero the readout columns `units` from episode `at_episode` on, or — when `after_convergence`
// — from the episode after the intact network's run has met the stop rule (paper §III-C).
struct LesionSchedule {
  std::vector<int> units;
  int at_episode = 0;
  bool after_convergence = false;
};

struct PolicyIterationSettings {
  double gamma = 0.99;
  double sigma2 = 0.01;  // exploration variance, ε_t ~ N(0, σ² I_n)
  int T = 500;           // episode length (samples per regression)
  double tol = 1e-6;     // stop when ‖H_k − H_{k−1}‖_F ≤ tol ‖H_k‖_F
  int max_iter = 50;
  double divergence_bound = 1e8;  // ‖Ω‖ beyond this ends the run as "diverged"
  LstsqSolver solver = LstsqSolver::kQR;
  std::optional<LesionSchedule> lesion;
  // Optional task failure (e.g. the pole past 90° on MuJoCo): ends the run as "fell".
  std::function<bool(const Eigen::VectorXd&)> fell;
};

struct IterationRecord {
  int k = 0;
  double gamma = 0.0;
  int samples = 0;            // environment steps used by this iteration
  Eigen::MatrixXd W;          // W_k, the policy run in episode k
  Eigen::MatrixXd H;          // H_k, the learned Q-function of W_k
  Eigen::MatrixXd W_next;     // W_{k+1} = −H22⁻¹ H21
  double dH_rel = 0.0;        // ‖H_k − H_{k−1}‖_F / ‖H_k‖_F (NaN at k = 0)
  double episode_cost = 0.0;  // Σ_t c_t of the (noisy) episode
  bool lesioned = false;
  int rank = 0;                // numerical rank of Φ
  double cond_estimate = 0.0;  // max|R_ii| / min|R_ii| of the equilibrated Φ
  double seconds = 0.0;
};

struct LearnResult {
  LearnStatus status = LearnStatus::kMaxIter;
  std::string message;  // why the run ended, for a human
  Eigen::MatrixXd W;    // final policy
  int iterations = 0;   // episodes run
  int lesion_episode = -1;
  std::vector<IterationRecord> history;
  double wall_s = 0.0;
};

// One episode of T steps with u_t = W Ω_t + ε_t recorded as a Bellman regression
// Φ_t = φ([Ω_t; u_t]) − γ φ([Ω_{t+1}; W Ω_{t+1}]),  y_t = c_t = Ω_t'QΩ_t + u_t'Ru_t.
struct EpisodeData {
  Eigen::MatrixXd Phi;  // T × p, p = (n'+n)(n'+n+1)/2
  Eigen::VectorXd y;    // T
  double cost = 0.0;
  int steps = 0;        // steps completed (< T if the episode was cut short)
  LearnStatus status = LearnStatus::kConverged;  // kDiverged / kFell if cut short
  std::string message;
};
void CollectEpisode(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                    const Eigen::MatrixXd& W, const PolicyIterationSettings& s, Rng& rng,
                    EpisodeData& data);

struct LstsqResult {
  Eigen::VectorXd theta;
  int rank = 0;
  double cond_estimate = 0.0;
  bool full_rank = false;
};
// Solves Φθ ≈ y; Φ is overwritten (factorised in place).
LstsqResult SolveLeastSquares(Eigen::MatrixXd& Phi, const Eigen::VectorXd& y, LstsqSolver solver);

// Algorithm 1 from W0.  @throws std::invalid_argument on inconsistent shapes or settings.
LearnResult RunPolicyIteration(Plant& plant, const CostWeights& cost,
                               const InitialStateDistribution& D, const Eigen::MatrixXd& W0,
                               const PolicyIterationSettings& s, Rng& rng);

}  // namespace epinet
