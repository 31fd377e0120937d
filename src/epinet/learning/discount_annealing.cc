#include "epinet/learning/discount_annealing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "epinet/learning/learner_loop.h"
#include "epinet/learning/quadratic_features.h"

namespace epinet {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Num(double v) {
  std::ostringstream o;
  o.precision(4);
  o << v;
  return o.str();
}

}  // namespace

GrowthEstimate MeasureGrowthRate(Plant& plant, const InitialStateDistribution& D, const Eigen::MatrixXd& W,
                                 int length, int rollouts, const PolicyIterationSettings& ps, Rng& rng) {
  if (length < 2 || rollouts < 1) throw std::invalid_argument("MeasureGrowthRate: length ≥ 2 and rollouts ≥ 1");
  GrowthEstimate out;
  // S_t = Σ_r ‖Ω_t^r‖² over the common window of all rollouts.
  Eigen::VectorXd S = Eigen::VectorXd::Zero(length + 1);
  int window = length;
  Eigen::VectorXd Omega, u;
  for (int r = 0; r < rollouts; ++r) {
    Omega = D.Sample(rng);
    plant.Reset(Omega);
    const double start = std::max(Omega.norm(), 1e-300);
    S(0) += Omega.squaredNorm();
    int t = 0;
    for (; t < std::min(length, window); ++t) {
      u.noalias() = W * Omega;
      Omega = plant.Step(u);
      ++out.steps;
      const StateCheck check = CheckState(Omega, ps.divergence_bound, ps.fell);
      if (check.cut != StateCut::kNone) break;
      S(t + 1) += Omega.squaredNorm();
      if (check.norm > 1e6 * start) {
        ++t;
        break;
      }
    }
    window = std::min(window, t);
  }
  out.window = window;
  if (window < 1) {
    out.rate = std::numeric_limits<double>::infinity();
    return out;
  }
  const int h = window / 2;
  const double ratio = S(window) / std::max(S(h), 1e-300);
  out.rate = std::pow(std::max(ratio, 1e-300), 0.5 / (window - h));
  return out;
}

double DiscountFromGrowth(double g, double margin, double gamma_target) {
  if (!(g > 1.0)) return gamma_target;
  if (!std::isfinite(g)) return 0.0;
  return std::min(gamma_target, (margin / g) * (margin / g));
}

int RolloutLengthFromGrowth(double g, double growth, int max_length) {
  const int lo = std::min(5, max_length);
  if (!(g > 1.0)) return max_length;
  const double L = std::floor(std::log(growth) / std::log(g));
  if (!std::isfinite(L)) return lo;
  return std::clamp(static_cast<int>(std::min(L, 1e6)), lo, max_length);
}

namespace {

void CheckAnnealSettings(const AnnealSettings& as) {
  if (as.rollout_length < 2) throw std::invalid_argument("rollout_length must be at least 2");
  if (!(as.margin > 0 && as.margin < 1)) throw std::invalid_argument("anneal margin must lie in (0, 1)");
  if (!(as.rollout_growth > 1)) throw std::invalid_argument("rollout_growth must exceed 1");
  if (as.growth_length < 2 || as.growth_rollouts < 1 || as.max_stages < 1)
    throw std::invalid_argument("growth_rollouts and max_stages must be positive");
}

// One annealing run (steps 1–4 of the header) on the shared learner loop. A stage is the run of
// policy-iteration steps at one discount γ; the members below are the stage bookkeeping.
class Annealer {
 public:
  Annealer(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D, const Eigen::MatrixXd& W0,
           const PolicyIterationSettings& ps, const AnnealSettings& as, bool recover, bool start_at_target,
           Rng& rng)
      : plant_(plant), cost_(cost), D_(D), ps_(ps), as_(as), recover_(recover), rng_(rng), target_(ps.gamma),
        scale_(InitialStateScale(D)),
        loop_(plant, ps, "reached the iteration limit without meeting the stop rule"), W_(W0),
        buf_(plant.state_dim(), plant.input_dim()), gamma_(target_), L_(ps.T), need_gamma_(!start_at_target),
        gamma_cap_(target_), stages_(start_at_target ? 1 : 0), step_fraction_(as.bound_step) {}

  LearnResult Run() {
    for (int k = 0; !loop_.stopped(); ++k) {
      loop_.Begin(k);
      if (!StartIteration()) break;
      const LoopStep next = Iterate(k);
      if (next == LoopStep::kConverged) loop_.End(LearnStatus::kConverged, ConvergedMessage(k));
      if (next == LoopStep::kConverged || next == LoopStep::kEnded) break;
    }
    return loop_.Finish(W_);
  }

 private:
  bool StartIteration();
  LoopStep Iterate(int k);
  RolloutOutcome Collect(bool final_phase);
  LoopStep Reject(IterationRecord rec, LearnStatus status, std::string message);
  LoopStep Advance(IterationRecord rec, bool final_phase);
  void ChooseGamma();
  void FallBack();
  std::string MaxStagesMessage() const;
  std::string ConvergedMessage(int k) const;

  Plant& plant_;
  const CostWeights& cost_;
  const InitialStateDistribution& D_;
  const PolicyIterationSettings& ps_;
  const AnnealSettings& as_;
  const bool recover_;
  Rng& rng_;
  const double target_;  // γ_target = ps.gamma
  const double scale_;   // RMS size of D, for the growth cut
  LearnerLoop loop_;
  Eigen::MatrixXd W_;    // the policy in use
  TransitionBuffer buf_;

  double gamma_;             // the current stage's discount
  int L_;                    // rollout length of the current stage
  bool need_gamma_;          // the next iteration starts a new stage
  double gamma_cap_;         // upper bound for the next choice (lowered after a failure)
  double certified_ = 0.0;   // data-certified discount bound for the current W (0 = none)
  int pending_ = 0;          // environment steps not yet attributed to a record
  int stages_;
  int stage_iter_ = 0;
  int recoveries_ = 0;
  bool first_choice_ = true;
  int adaptive_steps_ = 0;   // stages whose γ came from the adaptive step
  int retreats_ = 0;         // adaptive steps that overshot and were taken again smaller
  double last_growth_ = kNaN;      // growth rate of the policy at the last choice of γ
  double step_fraction_;           // of the adaptive step; halved after each retreat
  bool stage_adaptive_ = false;    // the current stage's γ came from the adaptive step ...
  double stage_from_ = 0.0;        // ... taken from this γ, at which W is a certified fixed point
};

// A new stage when one is due (false at max_stages), then the stage's iteration limit.
bool Annealer::StartIteration() {
  if (need_gamma_) {
    if (stages_ >= as_.max_stages) {
      loop_.End(LearnStatus::kMaxIter, MaxStagesMessage());
      return false;
    }
    ChooseGamma();
    need_gamma_ = false;
  }
  if (stage_iter_ >= ps_.max_iter) {
    loop_.End(LearnStatus::kMaxIter, "the stage at gamma = " + Num(gamma_) +
                                         " did not meet the stop rule in max_iter = " + std::to_string(ps_.max_iter) +
                                         " iterations");
    return false;
  }
  return true;
}

// One iteration: collect, check the data, regress, certify, improve.
LoopStep Annealer::Iterate(int k) {
  const bool final_phase = gamma_ >= target_;
  const RolloutOutcome ro = Collect(final_phase);
  IterationRecord rec = loop_.Record(gamma_, W_);
  rec.samples = pending_ + ro.steps;
  pending_ = 0;
  rec.dH_rel = kNaN;  // set when the iteration yields a certified Q-function
  rec.episode_cost = ro.cost;
  const std::string where = "iteration " + std::to_string(k) + " (gamma = " + Num(gamma_) + "): ";

  const bool lost = final_phase ? ro.cuts > 0 : (ro.grew && ro.cuts * 2 > ro.rollouts);
  if (lost)
    return Reject(std::move(rec), ro.grew ? LearnStatus::kDiverged : LearnStatus::kFell, where + ro.message);
  const Evaluation ev = EvaluatePolicy(buf_, W_, gamma_, ps_.solver);
  RecordRegression(rec, ev.ls);
  if (!ev.ls.full_rank) {
    loop_.Fail(std::move(rec), LearnStatus::kRankDeficient,
               where + "the regression has rank " + std::to_string(ev.ls.rank) + " < p = " +
                   std::to_string(FeatureCount(plant_.state_dim() + plant_.input_dim())) + " (" +
                   std::to_string(buf_.size()) + " samples)");
    return LoopStep::kEnded;
  }
  rec.H = ev.H;
  const AdmissibilityCertificate cert = CertifyFromQFunction(rec.H, W_, cost_, gamma_);
  if (!cert.admissible || !ImprovePolicy(rec, plant_.input_dim()))
    return Reject(std::move(rec), LearnStatus::kDiverged,
                  where + "the policy in use is not admissible: " + cert.reason);
  return Advance(std::move(rec), final_phase);
}

// The iteration's data: at γ_target one Algorithm-1 episode of T steps, below it T samples in
// short rollouts of L steps (growth well beyond the expected g^L means g was underestimated).
RolloutOutcome Annealer::Collect(bool final_phase) {
  buf_.Clear();
  RolloutRequest req = RolloutRequestFor(ps_, final_phase ? ps_.T : L_, ps_.T);
  req.scale = scale_;
  req.growth_cut =
      final_phase ? (recover_ ? as_.detect_growth : 0.0) : as_.rollout_growth * as_.rollout_growth * 10.0;
  req.cut_is_fatal = final_phase;
  return CollectRollouts(plant_, cost_, D_, W_, req, rng_, buf_);
}

// The policy in use was found inadmissible: without recovery the run ends, with it the learner
// anneals again from W (the record is kept either way).
LoopStep Annealer::Reject(IterationRecord rec, LearnStatus status, std::string message) {
  if (!recover_) {
    loop_.Fail(std::move(rec), status, std::move(message));
    return LoopStep::kEnded;
  }
  FallBack();
  loop_.Commit(std::move(rec));
  return LoopStep::kContinue;
}

// W_{k+1} is taken. At γ_target the stop rule and the lesion schedule decide as in Algorithm 1;
// below it, a stage's fixed point raises γ (step 4).
LoopStep Annealer::Advance(IterationRecord rec, bool final_phase) {
  rec.dH_rel = loop_.stop_rule().Accept(rec.H);
  W_ = rec.W_next;
  ++stage_iter_;
  if (final_phase) return loop_.Keep(std::move(rec));
  if (loop_.stop_rule().Met(rec.dH_rel)) {
    if (stage_adaptive_) step_fraction_ = std::min(as_.bound_step, 2.0 * step_fraction_);
    certified_ = CertifyFromQFunction(rec.H, W_, cost_, gamma_).gamma_bound;
    need_gamma_ = true;
  }
  loop_.Commit(std::move(rec));
  return LoopStep::kContinue;
}

// Picks γ for the current W from its measured growth rate (step 1 / 4 of the header); a new
// stage starts with a fresh stop rule.
void Annealer::ChooseGamma() {
  const GrowthEstimate g = MeasureGrowthRate(plant_, D_, W_, as_.growth_length, as_.growth_rollouts, ps_, rng_);
  pending_ += g.steps;
  last_growth_ = g.rate;
  double next = DiscountFromGrowth(g.rate, as_.margin, target_);
  if (first_choice_ && as_.gamma0 > 0) next = std::min(as_.gamma0, target_);
  // Adaptive step: the margin rule cannot raise γ when the new policy's growth rate is held
  // near 1/sqrt(γ) by a mode the discounted optimum barely controls (an open-loop mode with
  // γ|λ|² just below 1 costs little to leave alone). Then step a fraction of the way to the
  // admissibility bound 1/g² instead: 1 − sqrt(γ) g halves each such stage.
  stage_adaptive_ = false;
  if (!first_choice_ && next <= gamma_ && g.rate > 1.0 && std::isfinite(g.rate)) {
    const double bound = std::min(target_, 1.0 / (g.rate * g.rate));
    if (bound > gamma_) {
      next = gamma_ + step_fraction_ * (bound - gamma_);
      stage_adaptive_ = true;
      stage_from_ = gamma_;
      ++adaptive_steps_;
    }
  }
  first_choice_ = false;
  if (certified_ > gamma_) next = std::max(next, std::min(target_, gamma_ + 0.9 * (certified_ - gamma_)));
  next = std::min(next, gamma_cap_);
  gamma_ = next;
  L_ = (gamma_ < target_) ? RolloutLengthFromGrowth(g.rate, as_.rollout_growth, as_.rollout_length) : ps_.T;
  gamma_cap_ = target_;
  loop_.stop_rule().Reset();
  stage_iter_ = 0;
  ++stages_;
}

// The policy in use was found inadmissible at γ: anneal again from it (step 3 / recovery).
void Annealer::FallBack() {
  need_gamma_ = true;
  if (stage_adaptive_ && stage_iter_ == 0) {
    // The adaptive step overshot (g, measured from finite rollouts, underestimates ρ when a
    // second mode is close): W is still the fixed point certified at stage_from; retreat there
    // and step again with half the fraction, below the γ that failed.
    gamma_cap_ = gamma_;
    gamma_ = stage_from_;
    step_fraction_ *= 0.5;
    stage_adaptive_ = false;
    ++retreats_;
    return;
  }
  gamma_cap_ = 0.8 * gamma_;
  certified_ = 0.0;
  ++recoveries_;
}

std::string Annealer::MaxStagesMessage() const {
  return "annealing used " + std::to_string(stages_) + " discount stages (max_stages) at gamma = " + Num(gamma_) +
         " without reaching the target " + Num(target_) + "; the last policy's growth rate " + Num(last_growth_) +
         " per step admits gamma < " + Num(last_growth_ > 1 ? 1.0 / (last_growth_ * last_growth_) : target_) + " (" +
         std::to_string(adaptive_steps_) + " adaptive step(s); docs/method.md §9)";
}

std::string Annealer::ConvergedMessage(int k) const {
  return "met the stop rule at gamma = " + Num(target_) + " after " + std::to_string(k + 1) + " iterations, " +
         std::to_string(stages_) + " discount stage(s)" +
         (recoveries_ ? ", " + std::to_string(recoveries_) + " fall-back(s) to annealing" : "") +
         (adaptive_steps_ ? ", " + std::to_string(adaptive_steps_) + " adaptive step(s)" : "") +
         (retreats_ ? ", " + std::to_string(retreats_) + " retreat(s)" : "");
}

}  // namespace

LearnResult RunDiscountAnnealing(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                                 const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps,
                                 const AnnealSettings& as, bool recover, bool start_at_target, Rng& rng) {
  CheckLearnerInputs(plant, cost, D, W0, ps);
  CheckAnnealSettings(as);
  return Annealer(plant, cost, D, W0, ps, as, recover, start_at_target, rng).Run();
}

}  // namespace epinet
