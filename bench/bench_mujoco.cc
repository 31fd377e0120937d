// MuJoCo backend costs:
//  * one 0.1 s control step of MujocoPlant (ctrl = b x, 50 substeps, state read-out, x update)
//    next to the raw mj_step substeps it runs, timed alternately in the same loop so machine
//    load affects both alike; the counter `ratio` must stay ≤ 1.2;
//  * a whole paper-settings `learn` of the cart-pole on MuJoCo (target < 0.5 s), and the
//    theta0_max = 2° run that converges;
//  * a full 41 × 41 region-of-attraction map of one controller (W* of MuJoCo's linearisation) on
//    the cart-pole, on MuJoCo and on the linearisation, with its certificate (epinet roa), on
//    1 and 2 threads (target: well under a minute on 2 cores).
#include <benchmark/benchmark.h>

#include <chrono>

#include "epinet/jobs/roa_job.h"
#include "epinet/plants/resolve.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"
#include "epinet/backends/mujoco_backend.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/mujoco/plant.h"
#include "epinet/plants/registry.h"

namespace epinet {
namespace {

void BM_ControlStepVsRawSubsteps(benchmark::State& state) {
  const MjModelPtr model = LoadMujocoModel(FindPlant("cartpole").DefaultModelPath());
  const JointMapping map = ResolveMapping(model.get(), {}, {}, 2, 1);
  const int n = 10;
  const Eigen::MatrixXd b = Eigen::MatrixXd::Constant(1, n, 0.05);
  MujocoPlant plant(model, map, b, 0.1);
  MjDataPtr raw = MakeMujocoData(model.get());
  const int N = plant.substeps();
  // A small stabilising-free input keeps the pole near upright over a benchmark run: reset
  // every 20 steps from the same state.
  Eigen::VectorXd Omega0 = Eigen::VectorXd::Zero(2 * 2 + n);
  Omega0(1) = 0.01;
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(n, 1e-3);
  using Clock = std::chrono::steady_clock;
  double t_plant = 0, t_raw = 0;
  long long steps = 0;
  for (auto _ : state) {
    if (steps % 20 == 0) {
      plant.Reset(Omega0);
      mj_resetData(model.get(), raw.get());
      raw->qpos[1] = 0.01;
    }
    const auto a = Clock::now();
    benchmark::DoNotOptimize(plant.Step(u).data());
    const auto b2 = Clock::now();
    raw->ctrl[0] = 0.01;
    for (int k = 0; k < N; ++k) mj_step(model.get(), raw.get());
    benchmark::DoNotOptimize(raw->qpos[0]);
    const auto c = Clock::now();
    t_plant += std::chrono::duration<double>(b2 - a).count();
    t_raw += std::chrono::duration<double>(c - b2).count();
    ++steps;
  }
  state.counters["plant_us"] = 1e6 * t_plant / steps;
  state.counters["raw_substeps_us"] = 1e6 * t_raw / steps;
  state.counters["ratio"] = t_plant / t_raw;
  state.counters["substeps"] = N;
}
BENCHMARK(BM_ControlStepVsRawSubsteps)->Unit(benchmark::kMicrosecond);

void BM_LearnCartPoleMujoco(benchmark::State& state) {
  Config s;
  s.Set("plant", "cartpole");
  s.Set("backend", ToString(BackendKind::kMujoco));
  s.Set("theta0_max", static_cast<double>(state.range(0)));
  const Settings resolved = Resolve(s);
  const MujocoBackend backend(resolved);  // model loading and linearisation outside the timed learn
  LearnReport r;
  for (auto _ : state) {
    r = RunLearn(resolved, backend);
    benchmark::DoNotOptimize(r.learn.W.data());
  }
  state.counters["episodes"] = r.learn.iterations;
  state.counters["W_rel_err"] = r.W_rel_err;
  state.counters["task_success"] = r.task.success ? 1 : 0;
  state.SetLabel(std::string("status ") + ToString(r.learn.status));
}
// 10 = the paper's training range, 2 = the range that converges on MuJoCo.
BENCHMARK(BM_LearnCartPoleMujoco)->Arg(10)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_RoaMapCartPole(benchmark::State& state) {
  Config s;
  s.Set("plant", "cartpole");
  s.Set("backend", ToString(BackendKind::kMujoco));
  RoaSettings g;
  g.points = 41;
  g.samples = 2000;
  g.jobs = static_cast<int>(state.range(0));
  RoaResult r;
  for (auto _ : state) {
    r = RunRoa(s, g);
    benchmark::DoNotOptimize(r.controllers.data());
  }
  // The study maps W* of the paper's model too: the time of one controller is half.
  state.counters["controllers"] = static_cast<double>(r.controllers.size());
  state.counters["episodes"] = static_cast<double>(r.controllers.size() * 2 * 41 * 41);
}
BENCHMARK(BM_RoaMapCartPole)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace epinet

int main(int argc, char** argv) {
  mju_user_warning = [](const char*) {};  // a paper-settings run may lose the pole; stay quiet
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
