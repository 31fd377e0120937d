// Time per policy iteration (episode + features + least-squares solve + greedy update) of the
// point mass at n = 10 (T = 500), 20 (T = 2p = 1980) and 40 (T = 2p = 7140), by solver, and a
// whole paper-settings `learn` of either plant. Counter H_eval_err: accuracy of the learned
// H_{W} against the known-model one, so speed is compared at equal accuracy.
#include <benchmark/benchmark.h>

#include "epinet/learning/greedy_policy.h"
#include "epinet/setup/settings.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/known_model/lqr.h"
#include "epinet/learning/policy_iteration.h"
#include "epinet/setup/problem.h"
#include "epinet/learning/quadratic_features.h"

namespace epinet {
namespace {

int PaperT(int n) { return n == 10 ? 500 : 2 * FeatureCount(2 * 2 + n + n); }

void BM_PolicyIteration(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto solver = static_cast<LstsqSolver>(state.range(1));
  Config c;
  c.n = n;
  c.T = PaperT(n);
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
  double err = 0.0;
  for (auto _ : state) {
    CollectEpisode(*plant, pr.cost, pr.D, W, ps, rng, data);
    const LstsqResult ls = SolveLeastSquares(data.Phi, data.y, solver);
    const Eigen::MatrixXd H = UnpackSymmetric(ls.theta, s.state_dim() + n);
    const Eigen::MatrixXd W_next = GreedyPolicy(H, n);
    benchmark::DoNotOptimize(W_next.data());
    err = (H - HW).norm() / HW.norm();
  }
  state.counters["T"] = s.T;
  state.counters["p"] = s.feature_count();
  state.counters["H_eval_err"] = err;
  state.SetLabel(ToString(solver));
}
BENCHMARK(BM_PolicyIteration)
    ->ArgsProduct({{10, 20}, {static_cast<long>(LstsqSolver::kQR), static_cast<long>(LstsqSolver::kColPivQR),
                              static_cast<long>(LstsqSolver::kNormal)}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PolicyIteration)->Args({40, static_cast<long>(LstsqSolver::kQR)})->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_Learn(benchmark::State& state) {
  Config s;
  s.plant = state.range(0) == 0 ? PlantKind::kPointMass : PlantKind::kCartPole;
  double err = 0.0;
  int episodes = 0;
  for (auto _ : state) {
    const LearnReport rep = RunLearn(Resolve(s));
    err = rep.W_rel_err;
    episodes = rep.learn.iterations;
  }
  state.counters["W_rel_err"] = err;
  state.counters["episodes"] = episodes;
  state.SetLabel(ToString(s.plant));
}
BENCHMARK(BM_Learn)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace epinet

BENCHMARK_MAIN();
