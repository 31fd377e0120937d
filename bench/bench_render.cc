// Offscreen rendering throughput at 640×480 (docs/method.md §7), frames per second side by side:
//   Raw       mjr_render + mjr_readPixels of the scene (plus mj_forward/mjv_updateScene and the
//             row flip, which every frame needs), fast settings: no MSAA, shadows, reflections;
//   Overlays  the same + overlays, nothing written;
//   Pipeline  the same + overlays (text, network bars, point-mass target/path) + H.264 encode
//             through the ffmpeg pipe (libx264 preset as given);
//   PipelinePng  render + overlays + a PNG file per frame (zlib level 1).
// Run: build/render/bench_render --benchmark_min_time=3
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>
#include <unistd.h>

#include "epinet/core/paths.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "epinet/backends/mujoco_backend.h"
#include "epinet/plants/problem.h"
#include "epinet/plants/resolve.h"
#include "epinet/render/episode_renderer.h"
#include "epinet/setup/config_keys.h"
#include "epinet/render/png_io.h"
#include "epinet/render/video_writer.h"

namespace {

using namespace epinet;
using namespace epinet::render;

struct Fixture {
  mjModel* m = nullptr;
  RecordedEpisode ep;
  PlantView view;
};

// The plant's view of its shipped model, as the render job builds it.
PlantView ViewOf(const std::string& plant) {
  Config c;
  c.Set("plant", plant);
  const Settings s = Resolve(c);
  Rng rng(s.seed);
  const Problem pr = BuildProblem(s, rng);
  const MujocoBackend backend(s);
  return pr.plant().View(pr, backend.info());
}

// 10 s of motion at 30 fps: the cart-pole swinging from 0.5 rad, the point mass pushed towards
// (1, 0.3); a made-up network activity for the bars.
Fixture& Get(bool cart) {
  static Fixture fx[2];
  Fixture& f = fx[cart ? 1 : 0];
  if (f.m) return f;
  const std::string path = epinet::ModelFile(std::string(cart ? "cartpole" : "pointmass") + ".xml");
  char err[1000] = "";
  f.m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
  if (!f.m) {
    std::fprintf(stderr, "%s: %s\n", path.c_str(), err);
    std::abort();
  }
  f.view = ViewOf(cart ? "cartpole" : "pointmass");
  mjData* d = mj_makeData(f.m);
  if (cart) d->qpos[1] = 0.5;
  const int sub = static_cast<int>(std::lround(1.0 / (30.0 * f.m->opt.timestep)));
  for (int k = 0; k < 300; ++k) {
    RecordedFrame fr;
    fr.time = d->time;
    fr.qpos = Eigen::Map<const Eigen::VectorXd>(d->qpos, f.m->nq);
    fr.x = Eigen::VectorXd::NullaryExpr(10, [&](Eigen::Index i) { return std::sin(0.6 * i + 2.0 * d->time); });
    f.ep.frames.push_back(fr);
    for (int s = 0; s < sub; ++s) {
      if (!cart) {
        d->ctrl[0] = 0.6 * (1.0 - d->qpos[0]) - 0.8 * d->qvel[0];
        d->ctrl[1] = 0.6 * (0.3 - d->qpos[1]) - 0.8 * d->qvel[1];
      }
      mj_step(f.m, d);
    }
  }
  f.ep.title = "benchmark";
  f.ep.k = 3;
  f.ep.lesion = {2, 7};
  mj_deleteData(d);
  return f;
}

RenderSettings Vga(const benchmark::State& state) {
  RenderSettings s;
  s.width = 640;
  s.height = 480;
  s.skybox = state.range(1) != 0;
  return s;
}

void BM_Raw(benchmark::State& state) {
  Fixture& f = Get(state.range(0) == 1);
  EpisodeRenderer r(f.m, f.view, Vga(state));
  r.FrameEpisodes({f.ep});
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(r.RenderScene(f.ep.frames[i].qpos).rgb.data());
    i = (i + 1) % f.ep.frames.size();
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Render + overlays, no output: the overlays' share of the pipeline.
void BM_Overlays(benchmark::State& state) {
  Fixture& f = Get(state.range(0) == 1);
  EpisodeRenderer r(f.m, f.view, Vga(state));
  r.FrameEpisodes({f.ep});
  const double scale = EpisodeXScale(f.ep);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(r.RenderFrame(f.ep, i, scale).rgb.data());
    i = (i + 1) % f.ep.frames.size();
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Pipeline(benchmark::State& state, const char* preset) {
  Fixture& f = Get(state.range(0) == 1);
  EpisodeRenderer r(f.m, f.view, Vga(state));
  r.FrameEpisodes({f.ep});
  const double scale = EpisodeXScale(f.ep);
  const std::string out = "/tmp/epinet_bench_render_" + std::to_string(::getpid()) + ".mp4";
  VideoOptions opt;
  opt.preset = preset;
  auto video = std::make_unique<VideoWriter>(out, 640, 480, 30.0, opt);
  size_t i = 0;
  for (auto _ : state) {
    video->Write(r.RenderFrame(f.ep, i, scale));
    i = (i + 1) % f.ep.frames.size();
  }
  video->Close();  // the encoder's tail is part of the cost
  std::remove(out.c_str());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_PipelinePng(benchmark::State& state) {
  Fixture& f = Get(state.range(0) == 1);
  EpisodeRenderer r(f.m, f.view, Vga(state));
  r.FrameEpisodes({f.ep});
  const double scale = EpisodeXScale(f.ep);
  const std::string out = "/tmp/epinet_bench_render_" + std::to_string(::getpid()) + ".png";
  size_t i = 0;
  for (auto _ : state) {
    WritePng(out, r.RenderFrame(f.ep, i, scale), 1);
    i = (i + 1) % f.ep.frames.size();
  }
  std::remove(out.c_str());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Args: cartpole (1) or point mass (0); the model's skybox on (1) or off (0). Wall time:
// llvmpipe and ffmpeg run in other threads.
void Cases(benchmark::internal::Benchmark* b) {
  b->ArgNames({"cartpole", "skybox"});
  for (int cart : {1, 0})
    for (int sky : {1, 0}) b->Args({cart, sky});
  b->UseRealTime()->Unit(benchmark::kMillisecond);
}
BENCHMARK(BM_Raw)->Apply(Cases);
BENCHMARK(BM_Overlays)->Apply(Cases);
BENCHMARK_CAPTURE(BM_Pipeline, veryfast, "veryfast")->Apply(Cases);
BENCHMARK_CAPTURE(BM_Pipeline, ultrafast, "ultrafast")->Apply(Cases);
BENCHMARK(BM_PipelinePng)->Apply(Cases);

}  // namespace

BENCHMARK_MAIN();
