#include "epinet/learning/learner_loop.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "epinet/learning/greedy_policy.h"

namespace epinet {

double StopRule::Accept(const Eigen::MatrixXd& H) {
  const double dH_rel = has_previous() ? (H - H_prev_).norm() / H.norm()
                                       : std::numeric_limits<double>::quiet_NaN();
  H_prev_ = H;
  return dH_rel;
}

LesionScheduler::LesionScheduler(Plant& plant, std::optional<LesionSchedule> schedule)
    : plant_(plant), schedule_(std::move(schedule)), applied_(!schedule_.has_value()) {
  plant_.SetLesion({});
}

void LesionScheduler::Apply(int episode) {
  plant_.SetLesion(schedule_->units);
  applied_ = true;
  episode_ = episode;
}

bool LesionScheduler::BeforeEpisode(int k) {
  if (applied_ || schedule_->after_convergence || k < schedule_->at_episode) return false;
  Apply(k);
  return true;
}

LoopStep LesionScheduler::StopRuleMet(int k) {
  if (!applied_ && schedule_->after_convergence) {
    Apply(k + 1);
    return LoopStep::kLesioned;
  }
  return applied_ ? LoopStep::kConverged : LoopStep::kContinue;
}

LearnerLoop::LearnerLoop(Plant& plant, const PolicyIterationSettings& ps, std::string unfinished)
    : plant_(plant), stop_rule_(ps.tol), lesion_(plant, ps.lesion), run_start_(Clock::now()), observer_(ps.observer) {
  result_.status = LearnStatus::kMaxIter;
  result_.message = std::move(unfinished);
}

bool LearnerLoop::Begin(int k) {
  k_ = k;
  iteration_start_ = Clock::now();
  return lesion_.BeforeEpisode(k);
}

IterationRecord LearnerLoop::Record(double gamma, const Eigen::MatrixXd& W) {
  result_.iterations = k_ + 1;
  IterationRecord rec;
  rec.k = k_;
  rec.gamma = gamma;
  rec.W = W;
  rec.lesioned = lesion_.lesioned();
  return rec;
}

void LearnerLoop::Commit(IterationRecord rec) {
  rec.seconds = std::chrono::duration<double>(Clock::now() - iteration_start_).count();
  rec.limits_total = plant_.limit_counts();
  result_.history.push_back(std::move(rec));
  if (observer_ && !stopped_ && !observer_(result_.history.back())) {
    stopped_ = true;
    End(LearnStatus::kStopped, "stopped by the caller after " + std::to_string(result_.iterations) + " episodes");
  }
}

bool LearnerLoop::Improve(IterationRecord& rec, const std::string& where) {
  std::string why;
  if (!ImprovePolicy(rec, plant_.input_dim(), &why)) {
    Fail(std::move(rec), LearnStatus::kDiverged, where + why);
    return false;
  }
  rec.dH_rel = stop_rule_.Accept(rec.H);
  return true;
}

LoopStep LearnerLoop::Keep(IterationRecord rec) {
  const bool met = stop_rule_.Met(rec.dH_rel);
  Commit(std::move(rec));
  return met ? lesion_.StopRuleMet(k_) : LoopStep::kContinue;
}

void LearnerLoop::End(LearnStatus status, std::string message) {
  result_.status = status;
  result_.message = std::move(message);
}

void LearnerLoop::Fail(IterationRecord rec, LearnStatus status, std::string message) {
  Commit(std::move(rec));
  End(status, std::move(message));
}

LearnResult LearnerLoop::Finish(const Eigen::MatrixXd& W) {
  result_.W = W;
  result_.lesion_episode = lesion_.lesion_episode();
  result_.wall_s = std::chrono::duration<double>(Clock::now() - run_start_).count();
  return std::move(result_);
}

void RecordRegression(IterationRecord& rec, const LstsqResult& ls) {
  rec.rank = ls.rank;
  rec.cond_estimate = ls.cond_estimate;
  rec.solver_used = ls.used;
}

bool ImprovePolicy(IterationRecord& rec, int n, std::string* why) {
  try {
    rec.W_next = GreedyPolicy(rec.H, n);
    return true;
  } catch (const std::domain_error& e) {
    if (why) *why = e.what();
    return false;
  }
}

StateCheck CheckState(const Eigen::VectorXd& Omega, double divergence_bound,
                      const std::function<bool(const Eigen::VectorXd&)>& fell, double growth_limit) {
  StateCheck out;
  out.norm = Omega.norm();
  if (!std::isfinite(out.norm) || out.norm > divergence_bound)
    out.cut = StateCut::kDiverged;
  else if (out.norm > growth_limit)
    out.cut = StateCut::kGrew;
  else if (fell && fell(Omega))
    out.cut = StateCut::kFell;
  return out;
}

std::string DescribeCut(const StateCheck& check, double divergence_bound, double growth_cut) {
  std::ostringstream msg;
  switch (check.cut) {
    case StateCut::kNone: break;
    case StateCut::kDiverged:
      msg << "state norm " << check.norm << " exceeded the bound " << divergence_bound;
      break;
    case StateCut::kGrew:
      msg << "state norm " << check.norm << " grew past " << growth_cut << " x the initial size";
      break;
    case StateCut::kFell:
      msg << "the task failed (fell)";
      break;
  }
  return msg.str();
}

}  // namespace epinet
