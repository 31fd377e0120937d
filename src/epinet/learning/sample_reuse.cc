#include "epinet/learning/sample_reuse.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "epinet/learning/greedy_policy.h"
#include "epinet/learning/quadratic_features.h"

namespace epinet {

LearnResult RunSampleReuse(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                           const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps,
                           const ReuseSettings& rs, Rng& rng) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  const int ns = plant.state_dim(), n = plant.input_dim(), N = ns + n;
  CheckLearnerInputs(plant, cost, D, W0, ps);
  if (rs.batch < 1 || rs.max_episodes < rs.batch) throw std::invalid_argument("reuse batch must lie in [1, max_episodes]");
  const int E = rs.episode_length > 0 ? rs.episode_length : ps.T;
  if (E < 1) throw std::invalid_argument("episode_length must be positive");

  LearnResult result;
  result.status = LearnStatus::kMaxIter;
  result.message = "reached max_iter without meeting the stop rule";
  Eigen::MatrixXd W = W0, H_prev;
  TransitionBuffer buf(ns, n);
  bool lesion_applied = !ps.lesion.has_value();
  plant.SetLesion({});
  int want_episodes = rs.batch;  // episodes to collect before the next regression
  int stored = 0;                // episodes in the buffer
  double prev_dH = std::numeric_limits<double>::quiet_NaN();

  for (int k = 0; k < ps.max_iter; ++k) {
    const auto t0 = Clock::now();
    if (!lesion_applied && !ps.lesion->after_convergence && k >= ps.lesion->at_episode) {
      plant.SetLesion(ps.lesion->units);
      lesion_applied = true;
      result.lesion_episode = k;
      if (k > 0) {  // the stored transitions belong to the intact plant
        buf.Clear();
        stored = 0;
        want_episodes = rs.batch;
      }
    }
    IterationRecord rec;
    rec.k = k;
    rec.gamma = ps.gamma;
    rec.W = W;
    rec.lesioned = lesion_applied && ps.lesion.has_value();
    result.iterations = k + 1;
    bool failed = false;
    for (int e = 0; e < want_episodes; ++e) {
      RolloutRequest req;
      req.length = E;
      req.total_steps = E;
      req.sigma2 = ps.sigma2;
      req.divergence_bound = ps.divergence_bound;
      req.fell = ps.fell;
      req.cut_is_fatal = true;
      const RolloutOutcome ro = CollectRollouts(plant, cost, D, W, req, rng, buf);
      rec.samples += ro.steps;
      rec.episode_cost += ro.cost;
      ++stored;
      if (ro.cuts > 0) {
        result.status = ro.grew ? LearnStatus::kDiverged : LearnStatus::kFell;
        result.message = "iteration " + std::to_string(k) + ": " + ro.message;
        failed = true;
        break;
      }
    }
    want_episodes = 0;
    auto finish = [&]() {
      rec.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
      rec.limits_total = plant.limit_counts();
      result.history.push_back(std::move(rec));
    };
    if (failed) {
      finish();
      break;
    }
    const Evaluation ev = EvaluatePolicy(buf, W, ps.gamma, ps.solver);
    rec.rank = ev.ls.rank;
    rec.cond_estimate = ev.ls.cond_estimate;
    if (!ev.ls.full_rank) {
      if (stored < rs.max_episodes) {  // more excitation, same policy
        want_episodes = 1;
        finish();
        continue;
      }
      result.status = LearnStatus::kRankDeficient;
      result.message = "iteration " + std::to_string(k) + ": the regression over " + std::to_string(buf.size()) +
                       " stored samples has rank " + std::to_string(ev.ls.rank) + " < p = " +
                       std::to_string(FeatureCount(N));
      finish();
      break;
    }
    rec.H = ev.H;
    try {
      rec.W_next = GreedyPolicy(rec.H, n);
    } catch (const std::domain_error& e) {
      result.status = LearnStatus::kDiverged;
      result.message = "iteration " + std::to_string(k) + ": " + e.what();
      finish();
      break;
    }
    rec.dH_rel = H_prev.size() ? (rec.H - H_prev).norm() / rec.H.norm() : std::numeric_limits<double>::quiet_NaN();
    const bool stop = rec.dH_rel <= ps.tol;
    // Policy iteration converges quadratically on exact data: a step that no longer shrinks
    // ‖ΔH‖ means the stored data limit the accuracy; add an on-policy episode.
    if (!stop && std::isfinite(prev_dH) && rec.dH_rel > rs.stall_ratio * prev_dH && stored < rs.max_episodes)
      want_episodes = 1;
    prev_dH = rec.dH_rel;
    W = rec.W_next;
    H_prev = rec.H;
    finish();
    if (stop) {
      if (!lesion_applied && ps.lesion->after_convergence) {
        plant.SetLesion(ps.lesion->units);
        lesion_applied = true;
        result.lesion_episode = k + 1;
        buf.Clear();
        stored = 0;
        want_episodes = rs.batch;
        prev_dH = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      if (lesion_applied) {
        result.status = LearnStatus::kConverged;
        result.message = "met the stop rule after " + std::to_string(k + 1) + " iterations on " +
                         std::to_string(stored) + " stored episode(s)";
        break;
      }
    }
  }
  result.W = W;
  result.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  return result;
}

}  // namespace epinet
