// The loop every learner strategy shares (docs/method.md §2 and §5, paper §II and §III-C): the
// stop rule, the lesion schedule, the per-iteration records, the greedy step and the checks
// that cut an episode short. A strategy supplies how it collects data with the policy W_k in
// use and learns H_k; LearnerLoop does the rest (policy_iteration.cc is this pattern):
//
//   LearnerLoop loop(plant, ps, "reached max_iter without meeting the stop rule");
//   for (int k = 0; k < ps.max_iter; ++k) {
//     loop.Begin(k);                                   // clock; a lesion due at k applies
//     ... collect with W (CheckState says when an episode must stop) ...
//     IterationRecord rec = loop.Record(gamma, W);     // counts iteration k
//     ... learn rec.H (RecordRegression); on failure loop.Fail(std::move(rec), status, why); break;
//     if (!loop.Improve(rec, where)) break;            // W_{k+1} and dH_rel, or ends as diverged
//     W = rec.W_next;
//     if (loop.Keep(std::move(rec)) == LoopStep::kConverged) { loop.End(kConverged, ...); break; }
//   }
//   return loop.Finish(W);
//
// A strategy that stores data drops what it holds of the intact plant when Begin returns true
// or Keep returns kLesioned (sample_reuse.cc).
#pragma once

#include <Eigen/Dense>
#include <chrono>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include "epinet/core/plant.h"
#include "epinet/learning/learn_result.h"

namespace epinet {

// Algorithm 1's stop rule ‖H_k − H_{k−1}‖_F ≤ tol ‖H_k‖_F (inclusive; never met by NaN).
// The first H of a sequence (after construction or Reset) has no predecessor: dH_rel = NaN.
// Resets: a strategy resets the rule where H_{k−1} stops estimating the same Q-function
// (annealing's new discount stage). A lesion does not reset it: the first lesioned H_k is
// compared with the last intact one, so the run cannot stop on the first lesioned episode.
class StopRule {
 public:
  explicit StopRule(double tol) : tol_(tol) {}
  // dH_rel = ‖H − H_prev‖_F / ‖H‖_F against the last accepted H (NaN without one); H becomes
  // the H_prev of the next call.
  double Accept(const Eigen::MatrixXd& H);
  bool Met(double dH_rel) const { return dH_rel <= tol_; }
  void Reset() { H_prev_.resize(0, 0); }
  bool has_previous() const { return H_prev_.size() > 0; }

 private:
  double tol_;
  Eigen::MatrixXd H_prev_;
};

// What a strategy does after an iteration.
enum class LoopStep {
  kContinue,   // go on (the stop rule is not met, or met while a lesion at a later episode is due)
  kLesioned,   // the stop rule was met and the lesion scheduled after convergence applied now,
               // from the next episode: go on (data stored from the intact plant are stale)
  kConverged,  // the stop rule was met with the schedule complete: the run has converged
  kEnded,      // the run has ended otherwise (its status and message are set)
};

// When a LesionSchedule applies (paper §III-C): before episode at_episode (0 = before learning),
// or, with after_convergence, from the episode after the one whose H met the stop rule. Until
// the scheduled lesion has applied, meeting the stop rule does not end the run.
class LesionScheduler {
 public:
  // Starts the plant intact (SetLesion({})).
  LesionScheduler(Plant& plant, std::optional<LesionSchedule> schedule);
  // Before episode k: applies a lesion scheduled at an episode ≤ k. True when it applied now.
  bool BeforeEpisode(int k);
  // The stop rule was met in episode k: kConverged, kLesioned (lesion applied for episode
  // k + 1) or kContinue (a lesion scheduled at a later episode is still due).
  LoopStep StopRuleMet(int k);
  bool lesioned() const { return applied_ && schedule_.has_value(); }
  int lesion_episode() const { return episode_; }  // first lesioned episode; −1 before

 private:
  void Apply(int episode);
  Plant& plant_;
  std::optional<LesionSchedule> schedule_;
  bool applied_;  // true from the start when nothing is scheduled
  int episode_ = -1;
};

// The bookkeeping of one run: the result being built, the lesion schedule, the stop rule, and
// each iteration's record (k, γ, W_k, lesion flag, time, the plant's limit counts).
class LearnerLoop {
 public:
  // The run starts with status max_iter and `unfinished` as its message (the message of a run
  // that ends without meeting the stop rule); the plant starts intact.
  LearnerLoop(Plant& plant, const PolicyIterationSettings& ps, std::string unfinished);
  // Starts iteration k (its clock); a lesion due at k applies. True when it applied now.
  bool Begin(int k);
  // Counts iteration k as run and returns its record with k, γ, W_k and `lesioned` filled in.
  IterationRecord Record(double gamma, const Eigen::MatrixXd& W);
  // Appends rec to the history with the iteration's seconds and plant.limit_counts().
  void Commit(IterationRecord rec);
  // The greedy step W_{k+1} = −H22⁻¹ H21 into rec.W_next (ImprovePolicy) and rec.dH_rel from the
  // stop rule. False when H22 is not positive definite: the run has then ended as diverged
  // (message `where` + the reason) and rec has been moved into the history.
  bool Improve(IterationRecord& rec, const std::string& where);
  // Commits rec; when rec.dH_rel meets the stop rule, the lesion schedule decides what follows
  // (kConverged, kLesioned or kContinue); otherwise kContinue.
  LoopStep Keep(IterationRecord rec);
  // Ends the run with this status and message (the caller then leaves its loop).
  void End(LearnStatus status, std::string message);
  // Commit(rec) and End(status, message).
  void Fail(IterationRecord rec, LearnStatus status, std::string message);
  // The result, with the final policy W and the run's wall time.
  LearnResult Finish(const Eigen::MatrixXd& W);

  StopRule& stop_rule() { return stop_rule_; }
  const LesionScheduler& lesion() const { return lesion_; }
  const LearnResult& result() const { return result_; }
  // The observer asked the run to stop (its status is then "stopped" unless the iteration that
  // asked ended the run otherwise): a strategy leaves its loop before the next episode.
  bool stopped() const { return stopped_; }

 private:
  using Clock = std::chrono::steady_clock;
  Plant& plant_;
  StopRule stop_rule_;
  LesionScheduler lesion_;
  LearnResult result_;
  Clock::time_point run_start_, iteration_start_;
  int k_ = 0;
  std::function<bool(const IterationRecord&)> observer_;
  bool stopped_ = false;
};

// rec.rank, rec.cond_estimate and rec.solver_used from the regression that produced rec.H.
void RecordRegression(IterationRecord& rec, const LstsqResult& ls);

// The greedy step W_{k+1} = −H22⁻¹ H21 (GreedyPolicy) into rec.W_next, n the input dimension.
// False when H22 is not positive definite: rec.W_next stays empty, the reason goes to *why.
bool ImprovePolicy(IterationRecord& rec, int n, std::string* why = nullptr);

// Why an episode must stop at the state Ω reached, checked in this order: ‖Ω‖ not finite or
// beyond divergence_bound (diverged); beyond growth_limit (grew; +∞ = no such limit);
// fell(Ω) (the task failed, e.g. the pole past 90°).
enum class StateCut { kNone, kDiverged, kGrew, kFell };
struct StateCheck {
  StateCut cut = StateCut::kNone;
  double norm = 0.0;  // ‖Ω‖
};
StateCheck CheckState(const Eigen::VectorXd& Omega, double divergence_bound,
                      const std::function<bool(const Eigen::VectorXd&)>& fell,
                      double growth_limit = std::numeric_limits<double>::infinity());
// The cut for a message: "state norm ‖Ω‖ exceeded the bound B", "state norm ‖Ω‖ grew past
// G x the initial size" (G = growth_cut) or "the task failed (fell)".
std::string DescribeCut(const StateCheck& check, double divergence_bound, double growth_cut = 0.0);

}  // namespace epinet
