// Time per policy iteration (episode + features + least-squares solve + greedy update) of the
// point mass at n = 10 (T = 500), 20, 30 and 40 (T = 2p), by solver, as the learner runs it: one
// LeastSquares workspace per run, reserved before the first episode (docs/method.md §2). Counters:
//   first_ms    the first iteration of a run (after Reserve, as in the learner), timed on its own
//               (`auto` starts a workspace on csne: first_csne 1; docs/method.md §2);
//   iteration_ms the fastest later iteration (minimum, as the peer reports);
//   solve_ms    the least-squares solve alone (minimum over the iterations);
//   GFLOPs      the solve's flops over solve_ms, counting what the method used needs:
//               Tp² + p³/3 for the Gram-matrix methods, 2Tp² − 2p³/3 for Householder QR;
//   cond        the condition estimate, used_csne 1 if `auto` kept the fast path;
//   H_eval_err  accuracy of the learned H_W against the known-model one (equal-accuracy
//               comparison).
// And the DGEMM rate of Eigen at 2000 × 2000 on 1 and 2 threads, and a whole paper-settings
// `learn` of either plant.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>
#include <thread>

#include "epinet/jobs/learn_job.h"
#include "epinet/known_model/lqr.h"
#include "epinet/learning/greedy_policy.h"
#include "epinet/learning/least_squares.h"
#include "epinet/learning/policy_iteration.h"
#include "epinet/learning/quadratic_features.h"
#include "epinet/plants/problem.h"
#include "epinet/plants/resolve.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"

namespace epinet {
namespace {

using Clock = std::chrono::steady_clock;

int PaperT(int n) { return n == 10 ? 500 : 2 * FeatureCount(2 * 2 + n + n); }

double SolveFlops(double T, double p, LstsqSolver used) {
  return used == LstsqSolver::kCSNE || used == LstsqSolver::kMixed ? T * p * p + p * p * p / 3
                                                                     : 2 * T * p * p - 2 * p * p * p / 3;
}

void BM_PolicyIteration(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto solver = static_cast<LstsqSolver>(state.range(1));
  Config c;
  c.Set("n", n);
  c.Set("T", PaperT(n));
  const Settings s = Resolve(c);
  Rng rng(s.seed);
  const Problem pr = BuildProblem(s, rng);
  auto plant = MakeLinearPlant(pr);
  // Evaluate a stabilising, non-optimal policy: half the optimal gain.
  const AugmentedSystem sys = pr.PaperSystem();
  const DareResult opt = DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, s.gamma);
  const Eigen::MatrixXd W = 0.5 * opt.W;
  const Eigen::MatrixXd HW =
      QFunction(sys.A, sys.B, pr.cost.Q, pr.cost.R, PolicyValue(sys.A, sys.B, pr.cost.Q, pr.cost.R, W, s.gamma), s.gamma);
  PolicyIterationSettings ps;
  ps.T = s.T;
  ps.solver = solver;
  EpisodeData data;
  // As RunPolicyIteration does: the workspace and Φ sized and touched before the first episode.
  LeastSquares lstsq;
  lstsq.Reserve(s.T, s.feature_count(), solver);
  data.Phi.setZero(s.T, s.feature_count());
  data.y.setZero(s.T);
  data.Z.setZero(s.T, s.state_dim() + n);
  data.Z_next.setZero(s.T, s.state_dim() + n);
  double err = 0.0, solve_s = 1e300, cond = 0.0, gram_s = 1e300, factor_s = 1e300, refine_s = 1e300;
  double episode_s = 1e300;
  int corrections = 0;
  LstsqSolver used = solver;
  auto iteration = [&] {
    const auto te = Clock::now();
    CollectEpisode(*plant, pr.cost, pr.D, W, ps, rng, data);
    const auto t0 = Clock::now();
    episode_s = std::min(episode_s, std::chrono::duration<double>(t0 - te).count());
    const LstsqResult& ls = lstsq.Solve(data.Phi, data.y, solver);
    solve_s = std::min(solve_s, std::chrono::duration<double>(Clock::now() - t0).count());
    gram_s = std::min(gram_s, lstsq.diagnostics().gram_s);
    factor_s = std::min(factor_s, lstsq.diagnostics().factor_s);
    refine_s = std::min(refine_s, lstsq.diagnostics().solve_s);
    corrections = lstsq.diagnostics().corrections;
    const Eigen::MatrixXd H = UnpackSymmetric(ls.theta, s.state_dim() + n);
    const Eigen::MatrixXd W_next = GreedyPolicy(H, n);
    benchmark::DoNotOptimize(W_next.data());
    err = (H - HW).norm() / HW.norm();
    cond = ls.cond_estimate;
    used = ls.used;
  };
  const auto t_first = Clock::now();
  iteration();
  const double first_s = std::chrono::duration<double>(Clock::now() - t_first).count();
  const LstsqSolver first_used = used;
  solve_s = gram_s = factor_s = refine_s = episode_s = 1e300;
  double iteration_s = 1e300;
  for (auto _ : state) {
    const auto ti = Clock::now();
    iteration();
    iteration_s = std::min(iteration_s, std::chrono::duration<double>(Clock::now() - ti).count());
  }
  state.counters["iteration_ms"] = iteration_s * 1e3;  // the fastest whole iteration (shared machine)
  state.counters["T"] = s.T;
  state.counters["p"] = s.feature_count();
  state.counters["H_eval_err"] = err;
  state.counters["first_ms"] = first_s * 1e3;
  state.counters["first_csne"] = first_used == LstsqSolver::kCSNE ? 1 : 0;
  state.counters["solve_ms"] = solve_s * 1e3;
  state.counters["GFLOPs"] = SolveFlops(s.T, s.feature_count(), used) / solve_s / 1e9;
  state.counters["cond"] = cond;
  state.counters["used_csne"] = used == LstsqSolver::kCSNE ? 1 : 0;
  state.counters["used_mixed"] = used == LstsqSolver::kMixed ? 1 : 0;
  state.counters["corrections"] = corrections;
  // Phases of a Gram-matrix solve (minima): Gram matrix (with the equilibration), Cholesky, the
  // solves and corrections.
  state.counters["episode_ms"] = episode_s * 1e3;  // the episode and its features
  state.counters["gram_ms"] = gram_s * 1e3;
  state.counters["factor_ms"] = factor_s * 1e3;
  state.counters["refine_ms"] = refine_s * 1e3;
  state.counters["threads"] = lstsq.threads();
  state.SetLabel(ToString(solver));
}
constexpr long kAuto = static_cast<long>(LstsqSolver::kAuto), kQR = static_cast<long>(LstsqSolver::kQR),
               kColPiv = static_cast<long>(LstsqSolver::kColPivQR), kNormal = static_cast<long>(LstsqSolver::kNormal),
               kCholQR2 = static_cast<long>(LstsqSolver::kCholQR2), kCSNE = static_cast<long>(LstsqSolver::kCSNE);
BENCHMARK(BM_PolicyIteration)
    ->ArgsProduct({{10, 20}, {kAuto, kQR, kCSNE, kColPiv, kNormal, kCholQR2}})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PolicyIteration)->ArgsProduct({{30}, {kAuto, kQR, kCSNE}})->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_PolicyIteration)->ArgsProduct({{40}, {kAuto, kCSNE}})->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_PolicyIteration)->Args({40, kQR})->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

// C = A B at 2000 × 2000 with Eigen, the columns of C split over `threads` std::threads: the
// matrix-multiply rate the Gram-matrix kernels can reach on this machine.
void BM_Dgemm(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const Eigen::Index m = 2000;
  const Eigen::MatrixXd A = Eigen::MatrixXd::Random(m, m), B = Eigen::MatrixXd::Random(m, m);
  Eigen::MatrixXd C(m, m);
  for (auto _ : state) {
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t)
      pool.emplace_back([&, t] {
        const Eigen::Index b = m * t / threads, e = m * (t + 1) / threads;
        C.middleCols(b, e - b).noalias() = A * B.middleCols(b, e - b);
      });
    C.leftCols(m / threads).noalias() = A * B.leftCols(m / threads);
    for (auto& th : pool) th.join();
    benchmark::DoNotOptimize(C.data());
  }
  state.counters["GFLOPs"] =
      benchmark::Counter(2.0 * m * m * m * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Dgemm)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Learn(benchmark::State& state) {
  Config s;
  s.Set("plant", state.range(0) == 0 ? "pointmass" : "cartpole");
  double err = 0.0;
  int episodes = 0;
  for (auto _ : state) {
    const LearnReport rep = RunLearn(Resolve(s));
    err = rep.W_rel_err;
    episodes = rep.learn.iterations;
  }
  state.counters["W_rel_err"] = err;
  state.counters["episodes"] = episodes;
  state.SetLabel(s.values.plant);
}
BENCHMARK(BM_Learn)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// A whole learn of the point mass at n = 20 (T = 2p, W0 = 0, seed 1) as `epinet learn` runs it:
// the first iteration against the median of the later ones (the learner's own per-iteration
// times, as iterations.csv records them), and how many used each solver.
void BM_LearnIterations(benchmark::State& state) {
  Config c;
  c.Set("n", static_cast<int>(state.range(0)));
  c.Set("T", PaperT(c.values.n));
  double first = 0.0, later = 0.0, total = 0.0;
  int episodes = 0, mixed = 0, csne = 0;
  for (auto _ : state) {
    const LearnReport rep = RunLearn(Resolve(c));
    const auto& h = rep.learn.history;
    std::vector<double> rest;
    for (std::size_t k = 1; k < h.size(); ++k) rest.push_back(h[k].seconds);
    std::sort(rest.begin(), rest.end());
    first = h.empty() ? 0.0 : h[0].seconds;
    later = rest.empty() ? 0.0 : rest[rest.size() / 2];
    total = rep.learn.wall_s;
    episodes = rep.learn.iterations;
    mixed = csne = 0;
    for (const auto& r : h) {
      mixed += r.solver_used == LstsqSolver::kMixed;
      csne += r.solver_used == LstsqSolver::kCSNE;
    }
  }
  state.counters["first_ms"] = first * 1e3;
  state.counters["later_median_ms"] = later * 1e3;
  state.counters["learn_ms"] = total * 1e3;
  state.counters["episodes"] = episodes;
  state.counters["used_mixed"] = mixed;
  state.counters["used_csne"] = csne;
}
BENCHMARK(BM_LearnIterations)->Arg(20)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

}  // namespace
}  // namespace epinet

BENCHMARK_MAIN();
