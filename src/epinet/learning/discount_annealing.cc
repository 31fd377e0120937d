#include "epinet/learning/discount_annealing.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "epinet/learning/greedy_policy.h"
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
      const double norm = Omega.norm();
      if (!std::isfinite(norm) || norm > ps.divergence_bound || (ps.fell && ps.fell(Omega))) break;
      S(t + 1) += Omega.squaredNorm();
      if (norm > 1e6 * start) {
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

LearnResult RunDiscountAnnealing(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                                 const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps,
                                 const AnnealSettings& as, bool recover, bool start_at_target, Rng& rng) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  CheckLearnerInputs(plant, cost, D, W0, ps);
  if (as.rollout_length < 2) throw std::invalid_argument("rollout_length must be at least 2");
  if (!(as.margin > 0 && as.margin < 1)) throw std::invalid_argument("anneal margin must lie in (0, 1)");
  if (!(as.rollout_growth > 1)) throw std::invalid_argument("rollout_growth must exceed 1");
  if (as.growth_length < 2 || as.growth_rollouts < 1 || as.max_stages < 1) throw std::invalid_argument("growth_rollouts and max_stages must be positive");
  const int ns = plant.state_dim(), n = plant.input_dim(), N = ns + n;
  const double target = ps.gamma;
  const double scale = InitialStateScale(D);

  LearnResult result;
  result.status = LearnStatus::kMaxIter;
  result.message = "reached the iteration limit without meeting the stop rule";
  Eigen::MatrixXd W = W0, H_prev;
  TransitionBuffer buf(ns, n);
  bool lesion_applied = !ps.lesion.has_value();
  plant.SetLesion({});

  double gamma = target;
  int L = ps.T;                // rollout length of the current stage
  bool need_gamma = !start_at_target;
  double gamma_cap = target;   // upper bound for the next choice (lowered after a failure)
  double certified = 0.0;      // data-certified discount bound for the current W (0 = none)
  int pending = 0;             // environment steps not yet attributed to a record
  int stages = start_at_target ? 1 : 0, stage_iter = 0, recoveries = 0;
  bool first_choice = true;
  int adaptive_steps = 0;      // stages whose γ came from the adaptive step
  int retreats = 0;            // adaptive steps that overshot and were taken again smaller
  double last_growth = kNaN;   // growth rate of the policy at the last choice of γ
  double step_fraction = as.bound_step;  // of the adaptive step; halved after each retreat
  bool stage_adaptive = false;  // the current stage's γ came from the adaptive step ...
  double stage_from = 0.0;      // ... taken from this γ, at which W is a certified fixed point

  // Picks γ for the current W from its measured growth rate (step 1 / 4 of the header).
  auto choose_gamma = [&]() {
    const GrowthEstimate g = MeasureGrowthRate(plant, D, W, as.growth_length, as.growth_rollouts, ps, rng);
    pending += g.steps;
    last_growth = g.rate;
    double next = DiscountFromGrowth(g.rate, as.margin, target);
    if (first_choice && as.gamma0 > 0) next = std::min(as.gamma0, target);
    // Adaptive step: the margin rule cannot raise γ when the new policy's growth rate is held
    // near 1/sqrt(γ) by a mode the discounted optimum barely controls (an open-loop mode with
    // γ|λ|² just below 1 costs little to leave alone). Then step a fraction of the way to the
    // admissibility bound 1/g² instead: 1 − sqrt(γ) g halves each such stage.
    stage_adaptive = false;
    if (!first_choice && next <= gamma && g.rate > 1.0 && std::isfinite(g.rate)) {
      const double bound = std::min(target, 1.0 / (g.rate * g.rate));
      if (bound > gamma) {
        next = gamma + step_fraction * (bound - gamma);
        stage_adaptive = true;
        stage_from = gamma;
        ++adaptive_steps;
      }
    }
    first_choice = false;
    if (certified > gamma) next = std::max(next, std::min(target, gamma + 0.9 * (certified - gamma)));
    next = std::min(next, gamma_cap);
    gamma = next;
    L = (gamma < target) ? RolloutLengthFromGrowth(g.rate, as.rollout_growth, as.rollout_length) : ps.T;
    gamma_cap = target;
    H_prev.resize(0, 0);
    stage_iter = 0;
    ++stages;
  };
  // The policy in use was found inadmissible at γ: anneal again from it (step 3 / recovery).
  auto fall_back = [&]() {
    if (stage_adaptive && stage_iter == 0) {
      // The adaptive step overshot (g, measured from finite rollouts, underestimates ρ when a
      // second mode is close): W is still the fixed point certified at stage_from; retreat there
      // and step again with half the fraction, below the γ that failed.
      need_gamma = true;
      gamma_cap = gamma;
      gamma = stage_from;
      step_fraction *= 0.5;
      stage_adaptive = false;
      ++retreats;
      return;
    }
    need_gamma = true;
    gamma_cap = 0.8 * gamma;
    certified = 0.0;
    ++recoveries;
  };

  for (int k = 0;; ++k) {
    const auto t0 = Clock::now();
    if (!lesion_applied && !ps.lesion->after_convergence && k >= ps.lesion->at_episode) {
      plant.SetLesion(ps.lesion->units);
      lesion_applied = true;
      result.lesion_episode = k;
    }
    if (need_gamma) {
      if (stages >= as.max_stages) {
        result.message = "annealing used " + std::to_string(stages) + " discount stages (max_stages) at gamma = " +
                         Num(gamma) + " without reaching the target " + Num(target) +
                         "; the last policy's growth rate " + Num(last_growth) + " per step admits gamma < " +
                         Num(last_growth > 1 ? 1.0 / (last_growth * last_growth) : target) + " (" +
                         std::to_string(adaptive_steps) + " adaptive step(s); docs/method.md §9)";
        break;
      }
      choose_gamma();
      need_gamma = false;
    }
    if (stage_iter >= ps.max_iter) {
      result.message = "the stage at gamma = " + Num(gamma) + " did not meet the stop rule in max_iter = " +
                       std::to_string(ps.max_iter) + " iterations";
      break;
    }
    const bool final_phase = gamma >= target;
    buf.Clear();
    RolloutRequest req;
    req.sigma2 = ps.sigma2;
    req.divergence_bound = ps.divergence_bound;
    req.fell = ps.fell;
    req.scale = scale;
    req.total_steps = ps.T;
    if (final_phase) {  // Algorithm 1: one episode of T steps
      req.length = ps.T;
      req.growth_cut = recover ? as.detect_growth : 0.0;
      req.cut_is_fatal = true;
    } else {  // short rollouts; growth well beyond the expected g^L means g was underestimated
      req.length = L;
      req.growth_cut = as.rollout_growth * as.rollout_growth * 10.0;
      req.cut_is_fatal = false;
    }
    const RolloutOutcome ro = CollectRollouts(plant, cost, D, W, req, rng, buf);
    result.iterations = k + 1;

    IterationRecord rec;
    rec.k = k;
    rec.gamma = gamma;
    rec.samples = pending + ro.steps;
    pending = 0;
    rec.W = W;
    rec.dH_rel = kNaN;  // set below when the iteration yields a certified Q-function
    rec.episode_cost = ro.cost;
    rec.lesioned = lesion_applied && ps.lesion.has_value();
    auto finish = [&](IterationRecord& r) {
      r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
      r.limits_total = plant.limit_counts();
      result.history.push_back(std::move(r));
    };
    const std::string where = "iteration " + std::to_string(k) + " (gamma = " + Num(gamma) + "): ";

    const bool lost = final_phase ? ro.cuts > 0 : (ro.grew && ro.cuts * 2 > ro.rollouts);
    if (lost) {
      if (!recover) {
        result.status = ro.grew ? LearnStatus::kDiverged : LearnStatus::kFell;
        result.message = where + ro.message;
        finish(rec);
        break;
      }
      fall_back();
      finish(rec);
      continue;
    }
    const Evaluation ev = EvaluatePolicy(buf, W, gamma, ps.solver);
    rec.rank = ev.ls.rank;
    rec.cond_estimate = ev.ls.cond_estimate;
    rec.solver_used = ev.ls.used;
    if (!ev.ls.full_rank) {
      result.status = LearnStatus::kRankDeficient;
      result.message = where + "the regression has rank " + std::to_string(ev.ls.rank) + " < p = " +
                       std::to_string(FeatureCount(N)) + " (" + std::to_string(buf.size()) + " samples)";
      finish(rec);
      break;
    }
    rec.H = ev.H;
    const AdmissibilityCertificate cert = CertifyFromQFunction(rec.H, W, cost, gamma);
    if (cert.admissible) {
      try {
        rec.W_next = GreedyPolicy(rec.H, n);
      } catch (const std::domain_error&) {
        rec.W_next.resize(0, 0);
      }
    }
    if (!cert.admissible || rec.W_next.size() == 0) {
      if (!recover) {
        result.status = LearnStatus::kDiverged;
        result.message = where + "the policy in use is not admissible: " + cert.reason;
        finish(rec);
        break;
      }
      fall_back();
      finish(rec);
      continue;
    }
    rec.dH_rel = H_prev.size() ? (rec.H - H_prev).norm() / rec.H.norm() : kNaN;
    W = rec.W_next;
    H_prev = rec.H;
    ++stage_iter;
    const bool stop = rec.dH_rel <= ps.tol;
    const Eigen::MatrixXd H_last = rec.H;
    finish(rec);
    if (!stop) continue;
    if (!final_phase) {  // stage fixed point: raise γ
      if (stage_adaptive) step_fraction = std::min(as.bound_step, 2.0 * step_fraction);
      certified = CertifyFromQFunction(H_last, W, cost, gamma).gamma_bound;
      need_gamma = true;
      continue;
    }
    if (!lesion_applied && ps.lesion->after_convergence) {
      plant.SetLesion(ps.lesion->units);
      lesion_applied = true;
      result.lesion_episode = k + 1;
      continue;
    }
    if (lesion_applied) {
      result.status = LearnStatus::kConverged;
      result.message = "met the stop rule at gamma = " + Num(target) + " after " + std::to_string(k + 1) +
                       " iterations, " + std::to_string(stages) + " discount stage(s)" +
                       (recoveries ? ", " + std::to_string(recoveries) + " fall-back(s) to annealing" : "") +
                       (adaptive_steps ? ", " + std::to_string(adaptive_steps) + " adaptive step(s)" : "") +
                       (retreats ? ", " + std::to_string(retreats) + " retreat(s)" : "");
      break;
    }
  }
  result.W = W;
  result.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  return result;
}

}  // namespace epinet
