// `epinet reproduce` and `epinet merge`.
#include <chrono>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "epinet/cli/commands.h"
#include "epinet/setup/settings.h"
#include "epinet/core/io.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/studies/reproduce.h"

#ifdef EPINET_WITH_RENDER
#include "epinet/jobs/render_job.h"
#include "epinet/render/video_writer.h"
#endif

namespace epinet {
namespace {

struct ReproduceFlags {
  std::string out = "runs/reproduce", only, shard, backends = "linear,mujoco";
  bool quick = false, no_report = false, video = false;
  int jobs = 0;
};

#ifdef EPINET_WITH_RENDER
// --video: the episodes a reader of the report wants to watch, rendered on MuJoCo with the
// policies learned on the linear model (as `epinet render`), into DIR/videos/.
void RenderVideos(const std::string& dir, bool quick) {
  struct Clip {
    std::string name, plant;
    bool learning;
    std::vector<int> lesion;
    std::string lesion_at;
  };
  const std::vector<Clip> clips = {
      {"cartpole", "cartpole", false, {}, "render"},
      {"pointmass", "pointmass", false, {}, "render"},
      {"cartpole-learning", "cartpole", true, {}, "render"},
      {"pointmass-lesion80-relearned", "pointmass", true, {0, 1, 2, 3, 4, 5, 6, 7}, "converged"},
  };
  EnsureDirectory(dir + "/videos");
  for (const Clip& c : clips) {
    render::RenderJobSettings job;
    job.plant = c.plant;
    job.learning = c.learning;
    job.lesion = c.lesion;
    job.lesion_at = c.lesion_at;
    if (c.learning) job.duration_s = c.plant == std::string("cartpole") ? 4.0 : 6.0;
    if (quick) {
      job.render.width = 320;
      job.render.height = 240;
    }
    job.out.video_path = dir + "/videos/" + c.name + ".mp4";
    const render::RenderJobResult r = render::RunRenderJob(job);
    std::cout << "  video:  " << job.out.video_path << " (" << r.episodes << " episode" << (r.episodes == 1 ? "" : "s")
              << ", " << r.policy_source << ")\n";
  }
}
#endif

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) v.push_back(item);
  return v;
}

int DoReproduce(const ReproduceFlags& f) {
  ReproduceOptions o;
  o.out = f.out;
  o.quick = f.quick;
  if (f.jobs < 0) throw ConfigError("--jobs must be positive");
  o.jobs = f.jobs;
  o.only = SplitList(f.only);
  o.backends.clear();
  for (const auto& b : SplitList(f.backends)) {
    BackendKind kind;
    try {
      kind = ParseBackendKind(b);
    } catch (const ConfigError&) {
      throw ConfigError("unknown backend \"" + b + "\" in --backends (expected linear or mujoco)");
    }
    if (std::find(o.backends.begin(), o.backends.end(), kind) != o.backends.end())
      throw ConfigError("--backends lists \"" + b + "\" twice");
    o.backends.push_back(kind);
  }
  if (o.backends.empty()) throw ConfigError("--backends must name at least one backend");
  if (!f.shard.empty()) {
    const auto slash = f.shard.find('/');
    try {
      if (slash == std::string::npos) throw std::invalid_argument("");
      o.shard_index = std::stoi(f.shard.substr(0, slash)) - 1;
      o.shard_count = std::stoi(f.shard.substr(slash + 1));
    } catch (const std::exception&) {
      throw ConfigError("--shard must be K/N with 1 <= K <= N, got \"" + f.shard + "\"");
    }
    if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count)
      throw ConfigError("--shard must be K/N with 1 <= K <= N, got \"" + f.shard + "\"");
  }
#ifdef EPINET_WITH_RENDER
  if (f.video && render::FindExecutable("ffmpeg").empty())
    throw ConfigError("--video needs ffmpeg on PATH (apt-get install ffmpeg, or ./setup.sh)");
#else
  if (f.video) throw ConfigError("--video needs the rendering library: rebuild with -DEPINET_RENDER=ON");
#endif
  PlanRuns(o);  // validates --only before any work
  CheckWritableOutput(o.out);
  const auto t0 = std::chrono::steady_clock::now();
  const int n = RunReproduce(o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "epinet reproduce: " << n << " runs in " << s << " s; CSVs in " << o.out << "/\n";
#ifdef EPINET_WITH_RENDER
  if (f.video) RenderVideos(o.out, o.quick);
#endif
  if (o.shard_count == 1 && !f.no_report && MakeReport(o.out))
    std::cout << "  report: " << o.out << "/report.md\n";
  return 0;
}

}  // namespace

Subcommand AddReproduceCommand(CLI::App& app) {
  auto f = std::make_shared<ReproduceFlags>();
  CLI::App* c = app.add_subcommand(
      "reproduce", "Run every experiment of the paper (and beyond) and write CSVs, figures and report.md.");
  c->add_option("--out", f->out, "output directory (default runs/reproduce)");
  c->add_flag("--quick", f->quick, "fewer seeds and lesion subsets, same experiments (under a minute)");
  c->add_option("--jobs", f->jobs, "parallel runs (default: all cores); results do not depend on it");
  std::string names;
  for (const auto& n : ExperimentNames()) names += (names.empty() ? "" : ", ") + n;
  c->add_option("--only", f->only, "comma-separated experiments: " + names);
  c->add_option("--shard", f->shard, "K/N: run the K-th of N disjoint slices (join them with epinet merge)");
  c->add_option("--backends", f->backends, "comma-separated: linear, mujoco (default both)");
  c->add_flag("--no-report", f->no_report, "write the CSVs only");
  c->add_flag("--video", f->video, "also render videos of learned, learning and lesioned episodes to DIR/videos/ "
                                   "(epinet render; needs ffmpeg)");
  return {c, [f] { return DoReproduce(*f); }};
}

Subcommand AddMergeCommand(CLI::App& app) {
  auto dirs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>("runs/reproduce");
  auto no_report = std::make_shared<bool>(false);
  CLI::App* c = app.add_subcommand("merge", "Join the shards of a reproduce run and make its report.");
  c->add_option("dirs", *dirs, "shard directories")->required();
  c->add_option("--out", *out, "merged output directory (default runs/reproduce)");
  c->add_flag("--no-report", *no_report, "write the CSVs only");
  return {c, [dirs, out, no_report] {
            CheckWritableOutput(*out);
            MergeShards(*dirs, *out);
            std::cout << "epinet merge: " << dirs->size() << " shards into " << *out << "/\n";
            if (!*no_report && MakeReport(*out)) std::cout << "  report: " << *out << "/report.md\n";
            return 0;
          }};
}

}  // namespace epinet
