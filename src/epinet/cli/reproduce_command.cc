// `epinet reproduce` and `epinet merge`.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "epinet/cli/cli.h"
#include "epinet/cli/commands.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/settings.h"
#include "epinet/core/io.h"
#include "epinet/core/output_set.h"
#include "epinet/core/strict.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/studies/output_tables.h"
#include "epinet/studies/reproduce.h"
#include "epinet/studies/runner.h"
#include "epinet/studies/sweep.h"

#ifdef EPINET_WITH_RENDER
#include "epinet/jobs/render_job.h"
#include "epinet/render/video_writer.h"
#endif

namespace epinet {
namespace {

struct ReproduceFlags {
  std::string out = "runs/reproduce", only, shard, backends = "linear,mujoco";
  bool quick = false, no_report = false, video = false, only_given = false, quiet = false, resume = false, force = false;
  bool fail_on_failed_run = false;
  int jobs = 0;
};

#ifdef EPINET_WITH_RENDER
// --video: the episodes a reader of the report wants to watch, rendered on MuJoCo with the
// policies learned on the linear model (as `epinet render`), into DIR/videos/.
void RenderVideos(const std::string& dir, bool quick, bool quiet) {
  struct Clip {
    std::string name, plant;
    bool learning;
    std::vector<int> lesion;
    std::string lesion_at;
    double seconds = 0.0;  // 0 = the plant's default
  };
  // Every paper plant's learned policy; the learning run of a plant with an unstable open loop
  // (from its stabilising W0), and of a stable one a relearning after 80 % of its units are
  // lesioned at convergence (paper §III-C).
  std::vector<Clip> clips;
  for (const PlantSpec* p : PaperPlants()) clips.push_back({p->name(), p->name(), false, {}, "render"});
  std::vector<int> lesion80;
  for (int u = 0; u < Settings{}.n * 8 / 10; ++u) lesion80.push_back(u);
  for (const PlantSpec* p : PaperPlants()) {
    if (p->open_loop_unstable())
      clips.push_back({std::string(p->name()) + "-learning", p->name(), true, {}, "render", p->learning_clip_seconds()});
    else
      clips.push_back({std::string(p->name()) + "-lesion80-relearned", p->name(), true, lesion80, "converged",
                       p->learning_clip_seconds()});
  }
  EnsureDirectory(dir + "/videos");
  for (const Clip& c : clips) {
    render::RenderJobSettings job;
    job.plant = c.plant;
    job.learning = c.learning;
    job.lesion = c.lesion;
    job.lesion_at = c.lesion_at;
    job.duration_s = c.seconds;
    if (quick) {
      job.render.width = 320;
      job.render.height = 240;
    }
    job.out.video_path = dir + "/videos/" + c.name + ".mp4";
    const render::RenderJobResult r = render::RunRenderJob(job);
    if (!quiet)
      std::cout << "  video:  " << job.out.video_path << " (" << r.episodes << " episode" << (r.episodes == 1 ? "" : "s")
              << ", " << r.policy_source << ")\n";
  }
}
#endif

int FailedConvergenceRuns(const std::string& csv);
void PrintReproduceSummary(const ReproduceFlags& f, const ReproduceStats& stats, double s, bool report);

int DoReproduce(const ReproduceFlags& f) {
  ReproduceOptions o;
  o.quick = f.quick;
  o.progress = !f.quiet;
  if (f.jobs < 0 || f.jobs > 4096) throw ConfigError("--jobs must lie in [0, 4096] (0 = all cores), got " + std::to_string(f.jobs));
  o.jobs = f.jobs;
  if (f.only_given) o.only = ParseNameList(f.only, "--only");
  o.backends.clear();
  for (const auto& b : ParseNameList(f.backends, "--backends")) {
    try {
      o.backends.push_back(ParseBackendKind(b));
    } catch (const ConfigError&) {
      throw ConfigError("unknown backend \"" + b + "\" in --backends (expected linear or mujoco)");
    }
  }
  if (!f.shard.empty()) {
    int k = 1, n = 1;
    ParseShard(f.shard, "--shard", k, n);
    o.shard_index = k - 1;
    o.shard_count = n;
  }
#ifdef EPINET_WITH_RENDER
  if (f.video && render::FindExecutable("ffmpeg").empty())
    throw ConfigError("--video needs ffmpeg on PATH (apt-get install ffmpeg, or ./setup.sh)");
#else
  if (f.video) throw ConfigError("--video needs the rendering library: rebuild with -DEPINET_RENDER=ON");
#endif
  if (f.resume && f.force)
    throw ConfigError("--resume and --force contradict each other (--resume continues the set in --out, --force replaces it)");
  PlanRuns(o);  // validates --only before any work
  // The whole set (CSVs, manifest, journal, videos, figures, report) is built in a staging
  // directory, .OUT.partial, and moved into place at the end: the directory holds the old set or
  // the new one. The staging directory outlives a kill, and --resume continues from its journal
  // (docs/journal.md). All of this is checked, and the lock taken, before any run starts.
  OutputSet set(f.out, "--out", StudySetOptions(f.resume, f.force));
  if (set.target_holds_set()) {
    CheckSetKind(set.target(), "reproduce", f.out, f.resume);
    if (f.resume) o.journal_imports.push_back(set.target() + "/" + kJournalFile);
  }
  o.out = set.staging();
  const auto t0 = std::chrono::steady_clock::now();
  ReproduceStats stats;
  double s = 0;
  try {
    stats = RunReproduce(o);
    s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
#ifdef EPINET_WITH_RENDER
    if (f.video) RenderVideos(o.out, o.quick, f.quiet);
#endif
  } catch (const std::exception&) {
    set.KeepPartial();  // what finished is resumed by the next run (--resume)
    throw;
  }
  const bool report = o.shard_count == 1 && !f.no_report;
  const std::string report_error = report ? MakeReport(o.out) : "";
  set.Commit();  // the CSVs stand without the report
  if (!report_error.empty())
    throw std::runtime_error("the report step failed: " + report_error + " (the CSVs are in " + f.out + "/)");
  const int failed = f.fail_on_failed_run ? FailedConvergenceRuns(f.out + "/convergence.csv") : 0;
  if (!f.quiet) PrintReproduceSummary(f, stats, s, report);
  if (failed > 0) {
    std::cerr << "epinet reproduce: " << failed << " run(s) of the convergence experiment did not converge ("
              << f.out << "/convergence.csv; exit " << kExitRunFailed << ", --fail-on-failed-run)\n";
    return kExitRunFailed;
  }
  return kExitSuccess;
}

// The runs of convergence.csv (one row per episode) whose status is not "converged": the
// paper's claim that every plant learns W*. The other experiments fail runs on purpose
// (thresholds, lesions, ranges).
int FailedConvergenceRuns(const std::string& csv) {
  std::ifstream in(csv);
  std::string line;
  if (!std::getline(in, line)) return 0;  // not in this --only selection or shard
  std::set<std::string> failed;
  while (std::getline(in, line)) {
    const std::string run = line.substr(0, line.find(','));
    const std::string status = line.substr(line.rfind(',') + 1);
    if (status != "converged") failed.insert(run);
  }
  return static_cast<int>(failed.size());
}

void PrintReproduceSummary(const ReproduceFlags& f, const ReproduceStats& stats, double s, bool report) {
  const int n = stats.runs;
  std::cout << "epinet reproduce: " << n << " runs";
  if (f.resume) std::cout << " (" << stats.resumed << " taken from the journal)";
  std::cout << " in " << s << " s; CSVs in " << f.out << "/\n";
  if (stats.journal.corrupt || stats.journal.mismatch)
    std::cout << "  journal: " << stats.journal.corrupt << " damaged record(s) and " << stats.journal.mismatch
              << " of another build ignored (their runs were computed again)\n";
  if (report) std::cout << "  report: " << f.out << "/report.md, " << f.out << "/report.html\n";
}

}  // namespace

Subcommand AddReproduceCommand(CLI::App& app) {
  auto f = std::make_shared<ReproduceFlags>();
  CLI::App* c = app.add_subcommand(
      "reproduce", "Run every experiment of the paper (and beyond) and write CSVs, figures and report.md.");
  c->add_option("--out", f->out, "output directory (default runs/reproduce)");
  c->add_flag("--quick", f->quick, "fewer seeds, lesion subsets and sizes: every experiment, smaller (a few minutes on 2 cores)");
  c->add_option("--jobs", f->jobs, "parallel runs (default: all cores); results do not depend on it");
  std::string names;
  for (const auto& n : ExperimentNames()) names += (names.empty() ? "" : ", ") + n;
  c->add_option("--only", f->only, "comma-separated experiments (default: all): " + names)->each([f](const std::string&) { f->only_given = true; });
  c->add_option("--shard", f->shard, "K/N: run the K-th of N disjoint slices (join them with epinet merge; default 1/1, all)");
  c->add_option("--backends", f->backends, "comma-separated: linear, mujoco (default both)");
  c->add_flag("--resume", f->resume, "continue an interrupted (or finished) run into --out: runs recorded in its "
                                     "journal and verified are not computed again (docs/journal.md)");
  c->add_flag("--force", f->force, "replace the set already in --out (and discard an unfinished run there)");
  c->add_flag("--no-report", f->no_report, "write the CSVs only");
  c->add_flag("--fail-on-failed-run", f->fail_on_failed_run,
              "exit 3 when a run of the convergence experiment did not converge (default: exit 0 once every run "
              "ran; the CSVs hold the statuses)");
  c->add_flag("--quiet", f->quiet, "no progress bar and no summary on success");
  c->add_flag("--video", f->video, "also render videos of learned, learning and lesioned episodes to DIR/videos/ "
                                   "(epinet render; needs ffmpeg)");
  return {c, [f] { return DoReproduce(*f); }};
}

Subcommand AddMergeCommand(CLI::App& app) {
  auto dirs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>("runs/reproduce");
  auto no_report = std::make_shared<bool>(false);
  auto allow_partial = std::make_shared<bool>(false);
  CLI::App* c = app.add_subcommand("merge", "Join the shards of a reproduce or sweep run and make its report (sweep: summary and figures).");
  c->add_option("dirs", *dirs, "shard directories")->required();
  c->add_option("--out", *out, "merged output directory (default runs/reproduce)");
  c->add_flag("--no-report", *no_report, "write the CSVs only");
  c->add_flag("--allow-partial", *allow_partial,
              "merge fewer shards than the run had (the manifest then says \"partial\": true)");
  return {c, [dirs, out, no_report, allow_partial] {
            for (const std::string& d : *dirs) {
              std::error_code ec;
              if (std::filesystem::equivalent(d, *out, ec))
                throw ConfigError("--out " + *out + " is one of the shards being merged");
            }
            OutputSet set(*out, "--out", ReplacingSet("manifest.json"));
            const nlohmann::json merged = MergeShards(*dirs, set.staging(), *allow_partial);
            // Sweep shards (epinet sweep --shard): the summary over the joined runs and a figure
            // per axis; reproduce shards: the report.
            const bool sweep = merged.value("kind", "") == "sweep";
            // A set already in --out is replaced only by a merge of its own kind (a sweep merge
            // must not swap away a reproduce set, nor the other way round).
            if (set.target_holds_set()) CheckSetKind(set.target(), sweep ? "sweep" : "reproduce", *out, false);
            if (sweep) WriteSweepSummary(set.staging());
            if (sweep) WriteFileAtomic(set.staging() + "/grid.json", merged["grid"].dump(2) + "\n");
            const std::string report_error =
                *no_report ? "" : sweep ? MakeSweepFigures(set.staging()) : MakeReport(set.staging());
            const bool report = !*no_report;
            set.Commit();  // the merged CSVs stand without the report
            if (!report_error.empty())
              throw std::runtime_error("the report step failed: " + report_error + " (the CSVs are in " + *out + "/)");
            std::cout << "epinet merge: " << dirs->size() << " shards into " << *out << "/\n";
            if (report && !sweep) std::cout << "  report: " << *out << "/report.md\n";
            if (sweep) std::cout << "  runs.csv, summary.csv" << (report ? ", figures" : "") << " in " << *out << "/\n";
            return 0;
          }};
}

}  // namespace epinet
