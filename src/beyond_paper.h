// "Beyond the paper" experiments (issue 6), composed of `learn` runs on any backend: the
// cart-pole from W0 = 0 by discount annealing, the lesion-robustness table with and without
// recovery, and samples-to-accuracy curves of Algorithm 1 vs sample reuse. Plain structs;
// no printing, no files (the caller — `epinet reproduce` — owns the writers).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "config.h"
#include "learn_job.h"
#include "strategy.h"

namespace epinet {

// Environment steps until the learned W_{k+1} first reaches ‖W − W*‖/‖W*‖ ≤ tol (−1 if never).
long long SamplesTo(const LearnReport& rep, double tol);
// Environment steps of the whole run.
long long TotalSamples(const LearnResult& r);

// ---- Cart-pole (or any plant) from W0 = 0 with strategy "anneal" --------------------------
struct ZeroStartRun {
  std::uint64_t seed = 0;
  LearnStatus status = LearnStatus::kMaxIter;
  int iterations = 0;
  int stages = 0;                   // distinct discounts, the target's included
  std::vector<double> stage_gammas; // γ_0 < γ_1 < … = target (in the order used)
  long long samples = 0;            // environment steps in all
  long long samples_to_tol = -1;    // steps until W_{k+1} first met ‖W − W*‖/‖W*‖ ≤ tol
  double W_rel_err = 0.0;           // final
  bool task_success = false;
};
// Runs `base` with W0 = "zero", strategy "anneal" for each seed.  @throws ConfigError.
std::vector<ZeroStartRun> AnnealFromZero(const Settings& base, const std::vector<std::uint64_t>& seeds,
                                         double tol = 1e-8, const PlantBackend& backend = LinearBackend());

// ---- Lesion robustness with and without recovery (SPEC §5) --------------------------------
enum class LesionTiming { kBefore, kAtK1, kAfterConvergence };
const char* ToString(LesionTiming t);  // "before", "k1", "converged"

struct RecoveryTableSpec {
  Settings base;  // plant, backend keys, W0 (default: the paper's start, e.g. nominal cart-pole)
  std::vector<double> fractions{0.2, 0.5, 0.8};
  std::vector<LesionTiming> timings{LesionTiming::kBefore, LesionTiming::kAtK1, LesionTiming::kAfterConvergence};
  int k1 = 5;
  std::vector<std::uint64_t> seeds{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  int subsets = 4;  // random unit subsets per seed and fraction
  // "With recovery": Algorithm 1 with the fall-back to annealing ("paper" + recover), or
  // kAnneal (annealing strategy throughout; identical to Algorithm 1 from a stabilising W0
  // except for one growth-rate measurement).
  Strategy with = Strategy::kPaper;
};

struct RecoveryCell {
  double fraction = 0.0;
  LesionTiming timing = LesionTiming::kAfterConvergence;
  int trials = 0;
  int feasible = 0;          // the lesioned plant's DARE optimum passes the task check
  // Success: the run met the stop rule and its final policy passes the task check on the
  // lesioned plant.
  int without = 0;           // Algorithm 1 successes
  int with = 0;              // successes with recovery
  int with_feasible = 0;     // successes with recovery among the feasible trials
  int without_feasible = 0;
  long long samples_with = 0;     // environment steps, summed over the trials
  long long samples_without = 0;
};

// Unit subsets: round(fraction · n) units drawn without replacement from a generator seeded
// by (seed, subset, fraction), identical for the two arms.  @throws ConfigError.
std::vector<RecoveryCell> RecoveryTable(const RecoveryTableSpec& spec, const PlantBackend& backend = LinearBackend());
std::vector<int> LesionSubset(int n, double fraction, std::uint64_t seed, int subset);

// ---- Samples-to-accuracy curves -----------------------------------------------------------
struct AccuracyCurve {
  std::string plant;
  Strategy strategy = Strategy::kPaper;
  std::uint64_t seed = 0;
  std::vector<long long> samples;  // cumulative environment steps after each iteration
  std::vector<double> W_rel_err;   // ‖W_{k+1} − W*‖/‖W*‖ after each iteration
  long long samples_to_tol = -1;   // first cumulative count with W_rel_err ≤ tol (−1: never)
  double final_W_rel_err = 0.0;
  LearnStatus status = LearnStatus::kMaxIter;
};
// One curve per (strategy, seed) of `base` (its plant, backend, W0).  @throws ConfigError.
std::vector<AccuracyCurve> SamplesToAccuracy(const Settings& base, const std::vector<Strategy>& strategies,
                                             const std::vector<std::uint64_t>& seeds, double tol = 1e-8,
                                             const PlantBackend& backend = LinearBackend());

}  // namespace epinet
