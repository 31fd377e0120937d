// Experiments composed of `learn` runs on any backend, each implemented once and used by both
// `epinet reproduce` (which writes their rows) and the tests: lesion trials (the paper's
// robustness table, with and without recovery), the cart-pole learned from W0 = 0 by discount
// annealing, and samples-to-accuracy curves of Algorithm 1 against sample reuse (docs/method.md
// §5, docs/beyond_the_paper.md). Plain structs; no printing, no files.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "epinet/jobs/learn_job.h"
#include "epinet/learning/strategy.h"
#include "epinet/setup/settings.h"

namespace epinet {

// Environment steps until the learned W_{k+1} first reaches ‖W − W*‖/‖W*‖ ≤ tol (−1 if never).
long long SamplesTo(const LearnReport& rep, double tol);
// Environment steps of the whole run.
long long TotalSamples(const LearnResult& r);

// ---- Lesions (paper §III-C) ---------------------------------------------------------------
enum class LesionTiming { kBefore, kAtK1, kAfterConvergence };
const char* ToString(LesionTiming t);  // "before", "k1", "converged"
// The paper's lesion times: episode 0, episode k1 = 5, or after the intact run converged.
inline constexpr int kLesionK1 = 5;
LesionSchedule LesionAt(LesionTiming timing, const std::vector<int>& units, int k1 = kLesionK1);

// `count` distinct units of [0, n), sorted, drawn by a generator seeded with `seed` alone.
std::vector<int> RandomUnits(int n, int count, std::uint64_t seed);
// Subset number `subset` of round(fraction · n) units for the problem of seed `seed`: the
// robustness table's draw, RandomUnits(n, count, 1000 · seed + subset).
// @throws ConfigError if fraction is outside [0, 1].
std::vector<int> LesionSubset(int n, double fraction, std::uint64_t seed, int subset);

// One trial of the robustness table: learn with `units` lesioned at `timing` (on the config's
// backend, with recovery if `recover`), then judge the final policy and the lesioned plant's
// own optimum on the lesioned plant.
struct LesionTrial {
  LearnStatus status = LearnStatus::kMaxIter;
  bool task_success = false;       // the learned policy passes the task check on the lesioned plant
  bool dare_task_success = false;  // so does the lesioned plant's DARE optimum (the feasibility reference)
  double W_rel_err = 0.0;
  long long samples = 0;
  bool success() const { return status == LearnStatus::kConverged && task_success; }
};
// @throws ConfigError for bad settings.
LesionTrial RunLesionTrial(Config config, const std::vector<int>& units, LesionTiming timing, bool recover,
                           Strategy with = Strategy::kPaper);

struct RecoveryTableSpec {
  Config base;  // plant, backend keys, W0 (default: the paper's start, e.g. nominal cart-pole)
  std::vector<double> fractions{0.2, 0.5, 0.8};
  std::vector<LesionTiming> timings{LesionTiming::kBefore, LesionTiming::kAtK1, LesionTiming::kAfterConvergence};
  std::vector<std::uint64_t> seeds{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  int subsets = 4;  // random unit subsets per seed and fraction
  // "With recovery": Algorithm 1 with the fall-back to annealing ("paper" + recover), or
  // kAnneal (annealing strategy throughout).
  Strategy with = Strategy::kPaper;
};

struct RecoveryCell {
  double fraction = 0.0;
  LesionTiming timing = LesionTiming::kAfterConvergence;
  int trials = 0;
  int feasible = 0;          // the lesioned plant's DARE optimum passes the task check
  int without = 0;           // Algorithm 1 successes (converged + task on the lesioned plant)
  int with = 0;              // successes with recovery
  int with_feasible = 0;     // successes with recovery among the feasible trials
  int without_feasible = 0;
  long long samples_with = 0;     // environment steps, summed over the trials
  long long samples_without = 0;
};
// Every (fraction, timing) cell over seeds × subsets, both arms on the same units.
// @throws ConfigError.
std::vector<RecoveryCell> RecoveryTable(const RecoveryTableSpec& spec);

// ---- The cart-pole (or any plant) from W0 = 0 by discount annealing ------------------------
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
  // Per iteration: its discount, the cumulative environment steps and ‖W_{k+1} − W*‖/‖W*‖.
  std::vector<int> k;
  std::vector<double> gamma, W_rel_err_k;
  std::vector<long long> cumulative_samples;
};
// Runs `base` with W0 = "zero" and strategy "anneal" for each seed.  @throws ConfigError.
std::vector<ZeroStartRun> AnnealFromZero(const Config& base, const std::vector<std::uint64_t>& seeds,
                                         double tol = 1e-8);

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
std::vector<AccuracyCurve> SamplesToAccuracy(const Config& base, const std::vector<Strategy>& strategies,
                                             const std::vector<std::uint64_t>& seeds, double tol = 1e-8);

}  // namespace epinet
