#include "epinet/learning/sample_reuse.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "epinet/learning/learner_loop.h"
#include "epinet/learning/quadratic_features.h"

namespace epinet {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Steps per episode. @throws std::invalid_argument on inconsistent settings.
int EpisodeLength(const ReuseSettings& rs, const PolicyIterationSettings& ps) {
  if (rs.batch < 1 || rs.max_episodes < rs.batch)
    throw std::invalid_argument("reuse batch must lie in [1, max_episodes]");
  const int E = rs.episode_length > 0 ? rs.episode_length : ps.T;
  if (E < 1) throw std::invalid_argument("episode_length must be positive");
  return E;
}

// The transitions kept for re-evaluation and the episodes to add before the next regression.
struct EpisodeStore {
  EpisodeStore(int ns, int n, int batch) : buf(ns, n), wanted(batch) {}
  // The wanted on-policy episodes (u = W Ω + ε) into buf, their steps and cost added to rec;
  // it stops at the first episode cut short and returns that one's outcome (else the last).
  RolloutOutcome Collect(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                         const Eigen::MatrixXd& W, const RolloutRequest& req, Rng& rng, IterationRecord& rec) {
    RolloutOutcome ro;
    for (int e = 0; e < wanted && ro.cuts == 0; ++e) {
      ro = CollectRollouts(plant, cost, D, W, req, rng, buf);
      rec.samples += ro.steps;
      rec.episode_cost += ro.cost;
    }
    stored += wanted;
    wanted = 0;
    return ro;
  }
  // After a lesion the stored transitions of the intact plant no longer satisfy the lesioned
  // plant's Bellman identity: start again from a fresh batch.
  void DropIntact(int batch) {
    buf.Clear();
    stored = 0;
    wanted = batch;
  }
  TransitionBuffer buf;
  int stored = 0;  // episodes in buf
  int wanted;      // episodes to collect before the next regression
};

// Policy iteration converges quadratically on exact data: a step that no longer shrinks ‖ΔH‖
// (its ratio to the previous step above stall_ratio) means the stored data limit the accuracy.
bool Stalled(double dH_rel, double prev_dH, double stall_ratio) {
  return std::isfinite(prev_dH) && dH_rel > stall_ratio * prev_dH;
}

}  // namespace

LearnResult RunSampleReuse(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                           const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps,
                           const ReuseSettings& rs, Rng& rng) {
  const int ns = plant.state_dim(), n = plant.input_dim();
  CheckLearnerInputs(plant, cost, D, W0, ps);
  const int E = EpisodeLength(rs, ps);
  RolloutRequest episode = RolloutRequestFor(ps, E, E);
  episode.cut_is_fatal = true;

  LearnerLoop loop(plant, ps, "reached max_iter without meeting the stop rule");
  Eigen::MatrixXd W = W0;
  EpisodeStore store(ns, n, rs.batch);
  double prev_dH = kNaN;
  for (int k = 0; k < ps.max_iter && !loop.stopped(); ++k) {
    if (loop.Begin(k) && k > 0) store.DropIntact(rs.batch);
    IterationRecord rec = loop.Record(ps.gamma, W);
    const std::string where = "iteration " + std::to_string(k) + ": ";
    const RolloutOutcome ro = store.Collect(plant, cost, D, W, episode, rng, rec);
    if (ro.cuts > 0) {
      loop.Fail(std::move(rec), ro.grew ? LearnStatus::kDiverged : LearnStatus::kFell, where + ro.message);
      break;
    }
    const Evaluation ev = EvaluatePolicy(store.buf, W, ps.gamma, ps.solver);
    RecordRegression(rec, ev.ls);
    if (!ev.ls.full_rank) {
      if (store.stored < rs.max_episodes) {  // more excitation, same policy
        store.wanted = 1;
        loop.Commit(std::move(rec));
        continue;
      }
      loop.Fail(std::move(rec), LearnStatus::kRankDeficient,
                where + "the regression over " + std::to_string(store.buf.size()) + " stored samples has rank " +
                    std::to_string(ev.ls.rank) + " < p = " + std::to_string(FeatureCount(ns + n)));
      break;
    }
    rec.H = ev.H;
    if (!loop.Improve(rec, where)) break;
    // Stalled before the stop rule is met: add an on-policy episode.
    if (!loop.stop_rule().Met(rec.dH_rel) && Stalled(rec.dH_rel, prev_dH, rs.stall_ratio) &&
        store.stored < rs.max_episodes)
      store.wanted = 1;
    prev_dH = rec.dH_rel;
    W = rec.W_next;
    const LoopStep next = loop.Keep(std::move(rec));
    if (next == LoopStep::kLesioned) {
      store.DropIntact(rs.batch);
      prev_dH = kNaN;
    } else if (next == LoopStep::kConverged) {
      loop.End(LearnStatus::kConverged, "met the stop rule after " + std::to_string(k + 1) + " iterations on " +
                                            std::to_string(store.stored) + " stored episode(s)");
      break;
    }
  }
  return loop.Finish(W);
}

}  // namespace epinet
