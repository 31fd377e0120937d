#include "epinet/studies/beyond_paper.h"

#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <random>

#include "epinet/backends/factory.h"
#include "epinet/known_model/lqr.h"  // the lesioned plant's DARE optimum: the feasibility reference only

namespace epinet {
long long SamplesTo(const LearnReport& rep, double tol) {
  long long n = 0;
  for (size_t i = 0; i < rep.learn.history.size(); ++i) {
    n += rep.learn.history[i].samples;
    if (rep.metrics[i].W_rel_err <= tol) return n;
  }
  return -1;
}

long long TotalSamples(const LearnResult& r) {
  long long n = 0;
  for (const IterationRecord& h : r.history) n += h.samples;
  return n;
}

const char* ToString(LesionTiming t) {
  switch (t) {
    case LesionTiming::kBefore: return "before";
    case LesionTiming::kAtK1: return "k1";
    case LesionTiming::kAfterConvergence: return "converged";
  }
  return "unknown";
}

LesionSchedule LesionAt(LesionTiming timing, const std::vector<int>& units, int k1) {
  LesionSchedule l;
  l.units = units;
  l.at_episode = timing == LesionTiming::kAtK1 ? k1 : 0;
  l.after_convergence = timing == LesionTiming::kAfterConvergence;
  return l;
}

std::vector<int> RandomUnits(int n, int count, std::uint64_t seed) {
  std::vector<int> all(n);
  std::iota(all.begin(), all.end(), 0);
  Rng rng(seed);
  std::shuffle(all.begin(), all.end(), rng);
  std::vector<int> pick(all.begin(), all.begin() + count);
  std::sort(pick.begin(), pick.end());
  return pick;
}

std::vector<int> LesionSubset(int n, double fraction, std::uint64_t seed, int subset) {
  if (!(fraction >= 0 && fraction <= 1)) throw ConfigError("lesion fraction must lie in [0, 1]");
  const int count = static_cast<int>(std::lround(fraction * n));
  return RandomUnits(n, count, 1000 * seed + static_cast<std::uint64_t>(subset));
}

LesionTrial RunLesionTrial(Config c, const std::vector<int>& units, LesionTiming timing, bool recover,
                           Strategy with) {
  if (recover) {
    c.Set("strategy", ToString(with));
    c.Set("recover", true);
  }
  c.Set("lesion", LesionJson(LesionAt(timing, units)));
  const Settings s = Resolve(c);
  const std::unique_ptr<PlantBackend> backend = MakeBackend(s);
  const LearnReport rep = RunLearn(s, *backend);
  const Problem& pr = rep.problem;
  auto plant = backend->MakePlant(pr);
  plant->SetLesion(units);
  LesionTrial t;
  t.status = rep.learn.status;
  t.W_rel_err = rep.W_rel_err;
  t.samples = TotalSamples(rep.learn);
  t.task_success = rep.learn.W.allFinite() && RunTaskCheck(pr, *plant, rep.learn.W).success;
  try {
    const AugmentedSystem les = pr.ReferenceSystem(units);
    const Eigen::MatrixXd W_les = DiscountedDare(les.A, les.B, pr.cost.Q, pr.cost.R, s.gamma).W;
    t.dare_task_success = RunTaskCheck(pr, *plant, W_les).success;
  } catch (const std::invalid_argument&) {  // the lesioned plant is not stabilisable: no optimum
    t.dare_task_success = false;
  }
  return t;
}

std::vector<RecoveryCell> RecoveryTable(const RecoveryTableSpec& spec) {
  if (spec.subsets < 1 || spec.seeds.empty()) throw ConfigError("RecoveryTable needs seeds and subsets ≥ 1");
  std::vector<RecoveryCell> cells;
  for (double fraction : spec.fractions)
    for (LesionTiming timing : spec.timings) {
      RecoveryCell c;
      c.fraction = fraction;
      c.timing = timing;
      for (std::uint64_t seed : spec.seeds)
        for (int sub = 0; sub < spec.subsets; ++sub) {
          Config base = spec.base;
          base.Set("seed", seed);
          base.Set("strategy", ToString(Strategy::kPaper));
          base.Set("recover", false);
          const std::vector<int> units = LesionSubset(base.values.n, fraction, seed, sub);
          ++c.trials;
          const LesionTrial plain = RunLesionTrial(base, units, timing, /*recover=*/false);
          const LesionTrial rec = RunLesionTrial(base, units, timing, /*recover=*/true, spec.with);
          const bool feasible = plain.dare_task_success;
          c.feasible += feasible;
          c.without += plain.success();
          c.without_feasible += plain.success() && feasible;
          c.samples_without += plain.samples;
          c.with += rec.success();
          c.with_feasible += rec.success() && feasible;
          c.samples_with += rec.samples;
        }
      cells.push_back(c);
    }
  return cells;
}

std::vector<ZeroStartRun> AnnealFromZero(const Config& base, const std::vector<std::uint64_t>& seeds, double tol) {
  std::vector<ZeroStartRun> out;
  for (std::uint64_t seed : seeds) {
    Config c = base;
    c.Set("seed", seed);
    c.Set("W0", ToString(InitialPolicy::kZero));
    c.Set("strategy", ToString(Strategy::kAnneal));
    const Settings s = Resolve(c);
    const LearnReport rep = RunLearn(s);
    ZeroStartRun r;
    r.seed = seed;
    r.status = rep.learn.status;
    r.iterations = rep.learn.iterations;
    long long samples = 0;
    for (size_t i = 0; i < rep.learn.history.size(); ++i) {
      const IterationRecord& h = rep.learn.history[i];
      if (r.stage_gammas.empty() || r.stage_gammas.back() != h.gamma) r.stage_gammas.push_back(h.gamma);
      samples += h.samples;
      r.k.push_back(h.k);
      r.gamma.push_back(h.gamma);
      r.cumulative_samples.push_back(samples);
      r.W_rel_err_k.push_back(rep.metrics[i].W_rel_err);
    }
    r.stages = static_cast<int>(r.stage_gammas.size());
    r.samples = TotalSamples(rep.learn);
    r.samples_to_tol = SamplesTo(rep, tol);
    r.W_rel_err = rep.W_rel_err;
    r.task_success = rep.task.success;
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<AccuracyCurve> SamplesToAccuracy(const Config& base, const std::vector<Strategy>& strategies,
                                             const std::vector<std::uint64_t>& seeds, double tol) {
  std::vector<AccuracyCurve> out;
  std::unique_ptr<PlantBackend> backend;  // one loaded model for every curve (the backend ignores the strategy)
  for (Strategy kind : strategies)
    for (std::uint64_t seed : seeds) {
      Config c = base;
      c.Set("seed", seed);
      c.Set("strategy", ToString(kind));
      const Settings s = Resolve(c);
      if (!backend) backend = MakeBackend(s);
      const LearnReport rep = RunLearn(s, *backend);
      AccuracyCurve curve;
      curve.plant = s.plant;
      curve.strategy = kind;
      curve.seed = seed;
      curve.status = rep.learn.status;
      long long n = 0;
      for (size_t i = 0; i < rep.learn.history.size(); ++i) {
        n += rep.learn.history[i].samples;
        curve.samples.push_back(n);
        curve.W_rel_err.push_back(rep.metrics[i].W_rel_err);
      }
      curve.samples_to_tol = SamplesTo(rep, tol);
      curve.final_W_rel_err = rep.W_rel_err;
      out.push_back(std::move(curve));
    }
  return out;
}

}  // namespace epinet
