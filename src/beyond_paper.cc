#include "beyond_paper.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "lqr.h"  // the lesioned plant's DARE optimum: the feasibility reference only

namespace epinet {
namespace {

bool Success(const LearnReport& rep) { return rep.learn.status == LearnStatus::kConverged && rep.task.success; }

// Does the lesioned plant's DARE optimum do the task (on the backend's plant)?
bool Feasible(const Settings& s, const std::vector<int>& units, const PlantBackend& backend) {
  Rng rng(s.seed);
  Problem pr = BuildProblem(s, rng);
  backend.Prepare(pr);
  std::unique_ptr<Plant> plant = backend.MakePlant(pr);
  try {
    const AugmentedSystem sys = pr.ReferenceSystem(units);
    const DareResult opt = DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, s.gamma);
    plant->SetLesion(units);
    return RunTaskCheck(pr, *plant, opt.W).success;
  } catch (const std::invalid_argument&) {  // not stabilisable: no optimum
    return false;
  }
}

}  // namespace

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

std::vector<ZeroStartRun> AnnealFromZero(const Settings& base, const std::vector<std::uint64_t>& seeds, double tol,
                                         const PlantBackend& backend) {
  std::vector<ZeroStartRun> out;
  for (std::uint64_t seed : seeds) {
    Settings s = base;
    s.seed = seed;
    s.W0 = "zero";
    s.strategy.kind = Strategy::kAnneal;
    ResolveSettings(s);
    const LearnReport rep = RunLearn(s, backend);
    ZeroStartRun r;
    r.seed = seed;
    r.status = rep.learn.status;
    r.iterations = rep.learn.iterations;
    for (const IterationRecord& h : rep.learn.history)
      if (r.stage_gammas.empty() || r.stage_gammas.back() != h.gamma) r.stage_gammas.push_back(h.gamma);
    r.stages = static_cast<int>(r.stage_gammas.size());
    r.samples = TotalSamples(rep.learn);
    r.samples_to_tol = SamplesTo(rep, tol);
    r.W_rel_err = rep.W_rel_err;
    r.task_success = rep.task.success;
    out.push_back(std::move(r));
  }
  return out;
}

const char* ToString(LesionTiming t) {
  switch (t) {
    case LesionTiming::kBefore: return "before";
    case LesionTiming::kAtK1: return "k1";
    case LesionTiming::kAfterConvergence: return "converged";
  }
  return "unknown";
}

std::vector<int> LesionSubset(int n, double fraction, std::uint64_t seed, int subset) {
  if (!(fraction >= 0 && fraction <= 1)) throw ConfigError("lesion fraction must lie in [0, 1]");
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(subset), static_cast<std::uint32_t>(std::lround(fraction * 1e6))};
  Rng rng(seq);
  std::vector<int> units(n);
  std::iota(units.begin(), units.end(), 0);
  std::shuffle(units.begin(), units.end(), rng);
  units.resize(static_cast<size_t>(std::lround(fraction * n)));
  std::sort(units.begin(), units.end());
  return units;
}

std::vector<RecoveryCell> RecoveryTable(const RecoveryTableSpec& spec, const PlantBackend& backend) {
  if (spec.subsets < 1 || spec.seeds.empty()) throw ConfigError("RecoveryTable needs seeds and subsets ≥ 1");
  std::vector<RecoveryCell> cells;
  for (double fraction : spec.fractions)
    for (LesionTiming timing : spec.timings) {
      RecoveryCell c;
      c.fraction = fraction;
      c.timing = timing;
      for (std::uint64_t seed : spec.seeds)
        for (int sub = 0; sub < spec.subsets; ++sub) {
          Settings s = spec.base;
          s.seed = seed;
          LesionSchedule ls;
          ls.units = LesionSubset(s.n, fraction, seed, sub);
          ls.at_episode = timing == LesionTiming::kAtK1 ? spec.k1 : 0;
          ls.after_convergence = timing == LesionTiming::kAfterConvergence;
          s.lesion = ls;
          s.strategy.kind = Strategy::kPaper;
          s.strategy.recover = false;
          ResolveSettings(s);
          ++c.trials;
          const bool feasible = Feasible(s, ls.units, backend);
          c.feasible += feasible;
          const LearnReport plain = RunLearn(s, backend);
          const bool ok_without = Success(plain);
          c.without += ok_without;
          c.without_feasible += ok_without && feasible;
          c.samples_without += TotalSamples(plain.learn);
          Settings r = s;
          r.strategy.kind = spec.with;
          r.strategy.recover = true;
          const LearnReport rec = RunLearn(r, backend);
          const bool ok_with = Success(rec);
          c.with += ok_with;
          c.with_feasible += ok_with && feasible;
          c.samples_with += TotalSamples(rec.learn);
        }
      cells.push_back(c);
    }
  return cells;
}

std::vector<AccuracyCurve> SamplesToAccuracy(const Settings& base, const std::vector<Strategy>& strategies,
                                             const std::vector<std::uint64_t>& seeds, double tol,
                                             const PlantBackend& backend) {
  std::vector<AccuracyCurve> out;
  for (Strategy kind : strategies)
    for (std::uint64_t seed : seeds) {
      Settings s = base;
      s.seed = seed;
      s.strategy.kind = kind;
      ResolveSettings(s);
      const LearnReport rep = RunLearn(s, backend);
      AccuracyCurve c;
      c.plant = s.plant;
      c.strategy = kind;
      c.seed = seed;
      c.status = rep.learn.status;
      long long n = 0;
      for (size_t i = 0; i < rep.learn.history.size(); ++i) {
        n += rep.learn.history[i].samples;
        c.samples.push_back(n);
        c.W_rel_err.push_back(rep.metrics[i].W_rel_err);
      }
      c.samples_to_tol = SamplesTo(rep, tol);
      c.final_W_rel_err = rep.W_rel_err;
      out.push_back(std::move(c));
    }
  return out;
}

}  // namespace epinet
