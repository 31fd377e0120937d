// `epinet demo`: the main job in one command. Learns both plants on both backends (as `epinet
// learn`), writes a short report of the four runs (the convergence tables of `epinet reproduce`
// and its scripts/report.py: report.md and report.html), renders both policies learned on the
// linear model on the MuJoCo models (as `epinet render --policy`) and prints where it all is.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "epinet/backends/factory.h"
#include "epinet/cli/commands.h"
#include "epinet/core/io.h"
#include "epinet/core/output_set.h"
#include "epinet/core/progress.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/mujoco/model.h"
#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"
#include "epinet/studies/reproduce.h"

#ifdef EPINET_WITH_RENDER
#include "epinet/jobs/render_job.h"
#endif

namespace epinet {
namespace {

struct DemoFlags {
  std::string out = "runs/demo", renders = "renders";
  std::optional<long long> seed;
  bool quiet = false, quick = false;
};

struct DemoRun {
  const PlantSpec* plant;
  BackendKind backend;
  std::string dir;  // relative to --out
};

// The four runs: the paper's plants on both backends. A plant whose paper range of initial
// angles does not learn on MuJoCo trains there from its own (the cart-pole from θ0 ≤ 2°: from
// the paper's ±10° its episodes reach the nonlinear regime and the learner usually loses the
// pole, docs/method.md §6).
Config DemoConfig(const DemoRun& r, std::uint64_t seed) {
  Config c;
  c.values.plant = r.plant->name();
  c.values.backend = r.backend;
  c.Set("seed", seed);
  if (r.backend == BackendKind::kMujoco)
    if (const std::optional<double> range = r.plant->mujoco_training_theta0_max()) c.Set("theta0_max", *range);
  return c;
}

std::string Trim(const std::string& path) {
  std::string p = path;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  return p;
}

int DoDemo(const DemoFlags& f) {
  if (f.seed && *f.seed < 0) throw ConfigError("--seed must be non-negative");
  const std::uint64_t seed = f.seed ? static_cast<std::uint64_t>(*f.seed) : 1;
  const std::string out = Trim(f.out), renders = Trim(f.renders);
  std::vector<DemoRun> runs;
  for (const PlantSpec* p : PaperPlants())
    for (BackendKind b : {BackendKind::kLinear, BackendKind::kMujoco})
      runs.push_back({p, b, std::string("learn-") + p->name() + "-" + ToString(b)});
  std::vector<Settings> settings;
  for (const DemoRun& r : runs) settings.push_back(Resolve(DemoConfig(r, seed)));

#ifdef EPINET_WITH_RENDER
  // The renders: both plants, the policy learned on the linear model, on MuJoCo. Checked (name,
  // ffmpeg, a writable and unlocked place) before any compute.
  std::vector<render::RenderJobSettings> jobs;
  for (const PlantSpec* p : PaperPlants()) {
    render::RenderJobSettings job;
    job.plant = p->name();
    job.policy = out + "/learn-" + job.plant + "-linear/result.json";
    job.out.video_path = renders + "/" + job.plant + ".mp4";
    if (f.quick) {  // a glimpse: 1 s at 10 fps, 160×120
      job.render.width = 160;
      job.render.height = 120;
      job.out.fps = 10;
      job.duration_s = 1.0;
    }
    render::CheckOutputs(job.out, job.render.width, job.render.height);
    { const OutputFile probe(job.out.video_path, "--renders"); }
    jobs.push_back(job);
  }
#endif
  // The runs and the report are one output set: the directory holds the old set or the new one.
  OutputSet set(out, "--out", ReplacingSet("report/manifest.json"));
  RouteMujocoWarningsToStderr();
  const auto t0 = std::chrono::steady_clock::now();
  ProgressBar bar("demo", static_cast<long long>(runs.size()) + 1, "steps", !f.quiet);

  std::vector<LearnReport> reports;
  std::vector<TableRows> tables;
  for (size_t i = 0; i < runs.size(); ++i) {
    bar.Update(static_cast<long long>(i), "learning " + runs[i].dir);
    const std::unique_ptr<PlantBackend> backend = MakeBackend(settings[i]);
    reports.push_back(RunLearn(settings[i], *backend));
    WriteLearnOutputs(set.staging() + "/" + runs[i].dir, reports.back());
    tables.push_back(ConvergenceTables(reports.back(), *backend, /*detail=*/true));
  }
  bar.Update(static_cast<long long>(runs.size()), "report");
  ReproduceOptions ro;
  ro.out = set.staging() + "/report";
  ro.quick = f.quick;
  ro.backends = {BackendKind::kLinear, BackendKind::kMujoco};
  std::vector<size_t> all(runs.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  WriteTables(ro, {"convergence"}, tables, all, runs.size(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0);
  {
    // What the report must know beyond the CSVs: its title and the training range of each run
    // (the MuJoCo cart-pole's is not the paper's).
    json m = ReadJsonFile(ro.out + "/manifest.json");
    m["title"] = "epinet demo report";
    m["command"] = "demo";
    json ranges = json::object();
    for (size_t i = 0; i < runs.size(); ++i)
      if (settings[i].used.count("theta0_max"))
        ranges[std::string(runs[i].plant->name()) + "," + ToString(runs[i].backend)] = settings[i].theta0_max_deg;
    m["theta0_max_deg"] = ranges;
    json departures = json::object();
    for (size_t i = 0; i < runs.size(); ++i)
      departures[std::string(runs[i].plant->name()) + "," + ToString(runs[i].backend)] = PaperDepartures(settings[i]);
    m["departures"] = departures;
    m["seed"] = seed;
    WriteFileAtomic(ro.out + "/manifest.json", m.dump(2) + "\n");
  }
  if (const std::string e = MakeReport(ro.out); !e.empty())
    throw std::runtime_error("the report step failed: " + e + " (nothing was written to " + out + "/)");
  set.Commit();
  bar.Update(static_cast<long long>(runs.size()) + 1);
  bar.Finish();

#ifdef EPINET_WITH_RENDER
  std::vector<render::RenderJobResult> rendered;
  for (render::RenderJobSettings& job : jobs) {
    ProgressBar frames("render " + job.plant, 0, "frames", !f.quiet);
    job.out.progress = [&frames](long long done, long long total) { frames.Update(done, total, ""); };
    rendered.push_back(render::RunRenderJob(job));
    job.out.progress = nullptr;
  }
#endif
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (f.quiet) return 0;

  std::printf("epinet demo: both plants learned on both backends (seed %llu), %.1f s\n",
              static_cast<unsigned long long>(seed), wall);
  for (size_t i = 0; i < runs.size(); ++i) {
    const LearnReport& r = reports[i];
    std::printf("  %-9s %-6s %-9s %2d episodes  |W-W*|/|W*| = %7.1e  task %-7s  %s/%s/\n", runs[i].plant->name(),
                ToString(runs[i].backend), ToString(r.learn.status), r.learn.iterations, r.W_rel_err, r.task.success ? "success" : "failed", out.c_str(),
                runs[i].dir.c_str());
  }
  for (const PlantSpec* p : PaperPlants())
    if (const std::optional<double> range = p->mujoco_training_theta0_max())
      std::printf("  (the MuJoCo %s learns from theta0 <= %g deg, docs/method.md section 6)\n", p->name(), *range);
  std::printf("  report    %s/report/report.html (and report.md, figures, CSVs)\n", out.c_str());
#ifdef EPINET_WITH_RENDER
  for (size_t i = 0; i < jobs.size(); ++i)
    std::printf("  video     %s (%lld frames, the linear-model policy on MuJoCo)\n", jobs[i].out.video_path.c_str(),
                rendered[i].stats.frames);
#else
  std::printf("  videos    none: this epinet was built without rendering (-DEPINET_RENDER=OFF)\n");
#endif
  return 0;
}

}  // namespace

Subcommand AddDemoCommand(CLI::App& app) {
  auto f = std::make_shared<DemoFlags>();
  CLI::App* c = app.add_subcommand(
      "demo",
      "The main job in one command: learn both plants on both backends, write a short report (report.md and\n"
      "report.html), render both learned policies on the MuJoCo models, and print where everything is.");
  c->add_option("--out", f->out, "runs and report (default runs/demo): learn-PLANT-BACKEND/, report/");
  c->add_option("--renders", f->renders, "directory of the videos (default renders): pointmass.mp4, cartpole.mp4");
  c->add_option("--seed", f->seed, "random seed of every run (default 1)");
  c->add_flag("--quick", f->quick, "short, small videos (1 s at 10 fps, 160x120): the same runs and report");
  c->add_flag("--quiet", f->quiet, "print nothing on success (and no progress bar)");
  return {c, [f] { return DoDemo(*f); }};
}

}  // namespace epinet
