// What every learner strategy takes and returns: the settings of the policy-iteration loop
// (paper §II, Algorithm 1; docs/method.md §2), the lesion schedule (paper §III-C) and the
// per-iteration records of a run.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "epinet/core/cost.h"
#include "epinet/core/initial_state.h"
#include "epinet/core/plant.h"
#include "epinet/learning/least_squares.h"

namespace epinet {

// kStopped: the run's observer (PolicyIterationSettings::observer) asked it to stop.
enum class LearnStatus { kConverged, kMaxIter, kDiverged, kRankDeficient, kFell, kStopped };
const char* ToString(LearnStatus s);

// Zero the readout columns `units` from episode `at_episode` on, or — when `after_convergence`
// — from the episode after the intact network's run has met the stop rule (paper §III-C).
struct LesionSchedule {
  std::vector<int> units;
  int at_episode = 0;
  bool after_convergence = false;
};

struct IterationRecord;

struct PolicyIterationSettings {
  double gamma = 0.99;
  double sigma2 = 0.01;  // exploration variance, ε_t ~ N(0, σ² I_n)
  int T = 500;           // episode length (samples per regression)
  double tol = 1e-6;     // stop when ‖H_k − H_{k−1}‖_F ≤ tol ‖H_k‖_F
  int max_iter = 50;
  double divergence_bound = 1e8;  // ‖Ω‖ beyond this ends the run as "diverged"
  LstsqSolver solver = LstsqSolver::kAuto;
  std::optional<LesionSchedule> lesion;
  // Optional task failure (e.g. the pole past 90° on MuJoCo): ends the run as "fell".
  std::function<bool(const Eigen::VectorXd&)> fell;
  // Optional, called with each iteration's record once it is in the history (a caller's progress
  // or stop hook: the Python module's callback and its Ctrl-C check). Returning false ends the run
  // before its next episode with status "stopped", unless that iteration ended it otherwise.
  std::function<bool(const IterationRecord&)> observer;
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
  LstsqSolver solver_used = LstsqSolver::kQR;  // the solver that produced H (auto resolved)
  double seconds = 0.0;
  LimitCounts limits_total;    // plant.limit_counts() when the record was made (cumulative)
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

// The inputs every strategy checks before it runs: W0 is n × n', Q is n' × n', R is n × n, D has
// n' entries, T and max_iter are positive (n' = plant.state_dim(), n = plant.input_dim()).
// @throws std::invalid_argument naming the first mismatch.
void CheckLearnerInputs(const Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                        const Eigen::MatrixXd& W0, const PolicyIterationSettings& s);

}  // namespace epinet
