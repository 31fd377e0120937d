// `epinet sweep`: a grid of learn runs (studies/sweep.h, docs/sweeps.md).
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <regex>
#include <string>

#include "epinet/cli/cli.h"
#include "epinet/cli/commands.h"
#include "epinet/core/io.h"
#include "epinet/core/output_set.h"
#include "epinet/core/strict.h"
#include "epinet/core/subprocess.h"
#include "epinet/studies/output_tables.h"
#include "epinet/studies/sweep.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

struct SweepFlags {
  std::string grid, out = "runs/sweep", shard, partition, time, mem;
  int jobs = 0, shards = 0;
  std::optional<int> throttle, cpus;
  bool resume = false, force = false, keep_runs = false, isolate = false, dry_run = false, quiet = false;
  bool no_plot = false, slurm = false, submit = false, fail_on_failed_run = false;
};

// sbatch --parsable prints "ID" or "ID;CLUSTER".
std::string Submit(const std::vector<std::string>& argv) {
  const ProcessResult r = RunProcess(argv, /*capture=*/true);
  if (!r.started) throw std::runtime_error(r.error + " (is Slurm installed? the scripts are written; run submit.sh later)");
  std::string id = r.output.substr(0, r.output.find_first_of(";\r\n"));
  if (r.exit_code != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch failed (status " + std::to_string(r.exit_code) + "): " + LastLine(r.output));
  return id;
}

// Slurm's time limit forms (sbatch --time): minutes, minutes:seconds, hours:minutes:seconds,
// days-hours, days-hours:minutes, days-hours:minutes:seconds; minutes and seconds after a colon
// below 60; the whole above zero.
bool SlurmTime(const std::string& t) {
  static const std::regex form(R"(^(?:(\d{1,5})-)?(\d{1,7})(?::(\d{1,2}))?(?::(\d{1,2}))?$)");
  std::smatch m;
  if (!std::regex_match(t, m, form)) return false;
  const bool days = m[1].matched;
  if (days && m[4].matched && !m[3].matched) return false;
  long long total = 0;
  for (int i = 1; i <= 4; ++i)
    if (m[i].matched) {
      const long long v = std::stoll(m[i].str());
      if (i >= 3 && v >= 60) return false;
      total += v;
    }
  return total > 0;
}

// sbatch --mem: a positive integer, optionally K, M, G or T.
bool SlurmMemory(const std::string& mem) {
  static const std::regex form(R"(^[0-9]{1,12}[KMGT]?$)");
  return std::regex_match(mem, form) && mem.find_first_not_of("0KMGT") != std::string::npos;
}

int DoSlurm(const SweepFlags& f, const SweepPlan& plan, const std::string& grid_text) {
  if (!f.shard.empty()) throw ConfigError("--slurm makes the shards itself: give --shards N, not --shard");
  if (f.shards < 1 || f.shards > 100000) throw ConfigError("--slurm needs --shards N with N in [1, 100000]");
  if (f.throttle && (*f.throttle < 1 || *f.throttle > 100000))
    throw ConfigError("--throttle must lie in [1, 100000] (leave it out for no limit), got " + std::to_string(*f.throttle));
  if (f.cpus && (*f.cpus < 1 || *f.cpus > 4096))
    throw ConfigError("--cpus must lie in [1, 4096], got " + std::to_string(*f.cpus));
  if (!f.time.empty() && !SlurmTime(f.time))
    throw ConfigError("--time \"" + f.time + "\" is not a Slurm time limit (MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or "
                      "D-HH:MM:SS, above zero)");
  if (!f.mem.empty() && !SlurmMemory(f.mem))
    throw ConfigError("--mem \"" + f.mem + "\" is not a Slurm memory size (a positive integer with an optional unit K, M, "
                      "G or T, e.g. 2G)");
  const std::string out = fs::absolute(f.out).lexically_normal().string();
  // #SBATCH lines are not parsed by a shell and cannot quote: the paths they hold must be plain.
  if (out.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789/._+-") != std::string::npos)
    throw ConfigError("--slurm needs an --out path of letters, digits and /._+- only (#SBATCH lines cannot quote), got " + out);
  for (const auto& [flag, v] : {std::pair<const char*, std::string>{"--partition", f.partition}, {"--time", f.time}, {"--mem", f.mem}})
    if (v.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789:._,-") != std::string::npos)
      throw ConfigError(std::string(flag) + " \"" + v + "\" has characters an #SBATCH line cannot hold");
  (void)plan;
  SlurmOptions o;
  o.out = out;
  o.grid_text = grid_text;
  o.epinet = fs::read_symlink("/proc/self/exe").string();
  o.shards = f.shards;
  o.throttle = f.throttle.value_or(0);
  o.cpus = f.cpus.value_or(1);
  o.partition = f.partition;
  if (!f.time.empty()) o.time = f.time;
  if (!f.mem.empty()) o.mem = f.mem;
  o.keep_runs = f.keep_runs;
  o.isolate = f.isolate;
  OutputSet set(out + "/slurm", "--out", ReplacingSet("array.sbatch"));
  o.staging = set.staging();
  WriteSlurmScripts(o);
  set.Commit();
  if (!f.quiet)
    std::cout << "epinet sweep: " << plan.runs.size() << " runs in " << f.shards << " shards; Slurm scripts in " << out
              << "/slurm/ (array.sbatch, merge.sbatch, submit.sh); shards go to " << out << "/shards/K, the merge to "
              << out << "/merged/\n";
  if (!f.submit) return 0;
  const std::string array = Submit({"sbatch", "--parsable", out + "/slurm/array.sbatch"});
  const std::string merge = Submit({"sbatch", "--parsable", "--dependency=afterok:" + array, out + "/slurm/merge.sbatch"});
  std::cout << "submitted: array job " << array << " (" << f.shards << " tasks), merge job " << merge << " (afterok:" << array
            << ")\n";
  return 0;
}

int DoSweep(const SweepFlags& f) {
  if (f.jobs < 0 || f.jobs > 4096) throw ConfigError("--jobs must lie in [0, 4096] (0 = all cores), got " + std::to_string(f.jobs));
  if (!f.slurm) {
    if (f.submit) throw ConfigError("--submit needs --slurm");
    if (f.shards || f.throttle || f.cpus || !f.partition.empty() || !f.time.empty() || !f.mem.empty())
      throw ConfigError("--shards, --throttle, --cpus, --partition, --time and --mem are options of --slurm");
  }
  if (f.resume && f.force)
    throw ConfigError("--resume and --force contradict each other (--resume continues the sweep in --out, --force replaces it)");
  int k = 1, n = 1;
  if (!f.shard.empty()) ParseShard(f.shard, "--shard", k, n);
  const SweepPlan plan = PlanSweepFile(f.grid);  // every point resolved: bad input exits 2 here
  if (f.dry_run) {
    std::cout << SweepDryRun(plan, k - 1, n, f.jobs);
    return 0;
  }
  if (f.slurm) return DoSlurm(f, plan, plan.grid.dump(2) + "\n");
  // The set is built in .OUT.partial, which outlives a kill (and a failed run) and which
  // --resume continues from its journal (docs/journal.md). A directory that holds a sweep (its
  // manifest.json) is continued (--resume) or replaced (--force), never replaced silently; one
  // that holds another command's set, or any other non-empty directory, is refused.
  OutputSet set(f.out, "--out", StudySetOptions(f.resume, f.force, f.keep_runs ? std::vector<std::string>{"runs"}
                                                                                 : std::vector<std::string>{}));
  if (set.target_holds_set()) CheckSetKind(set.target(), "sweep", f.out, f.resume);
  SweepOptions o;
  o.out = set.target();
  o.staging = set.staging();
  o.jobs = f.jobs;
  o.shard_index = k - 1;
  o.shard_count = n;
  o.resume = f.resume;
  o.keep_runs = f.keep_runs;
  o.isolate = f.isolate;
  o.progress = !f.quiet;
  const bool whole = n == 1;
  SweepOutcome r;
  try {
    r = RunSweep(plan, o);
    if (whole) WriteSweepSummary(o.staging);
  } catch (const std::exception&) {
    set.KeepPartial();  // the finished runs are resumed by the next run (--resume)
    throw;
  }
  const std::string plot_error = whole && !f.no_plot ? MakeSweepFigures(o.staging) : "";
  set.Commit();
  if (!plot_error.empty())
    throw std::runtime_error("the figure step failed: " + plot_error + " (the CSVs are in " + f.out + "/)");
  if (!f.quiet) {
    std::cout << "epinet sweep: " << r.runs << " runs (" << r.runs - r.failed << " converged, " << r.failed << " not";
    if (r.resumed) std::cout << "; " << r.resumed << " already finished, not redone";
    std::cout << ") in " << r.wall_s << " s; runs.csv" << (whole ? ", summary.csv" : "") << " in " << f.out << "/\n";
    if (!whole) std::cout << "  shard " << k << "/" << n << ": join the shards with epinet merge\n";
  }
  // The grid ran and runs.csv holds every status: success, unless asked to fail on a failed run.
  if (f.fail_on_failed_run && r.failed > 0) {
    std::cerr << "epinet sweep: " << r.failed << " of " << r.runs << " runs did not converge (runs.csv in " << f.out
              << "/; exit " << kExitRunFailed << ", --fail-on-failed-run)\n";
    return kExitRunFailed;
  }
  return kExitSuccess;
}

}  // namespace

Subcommand AddSweepCommand(CLI::App& app) {
  auto f = std::make_shared<SweepFlags>();
  CLI::App* c = app.add_subcommand(
      "sweep", "Run a grid of learn configs (docs/sweeps.md) and write runs.csv, summary.csv and a figure per axis.");
  c->add_option("grid", f->grid,
                "GRID.json: {\"base\": {learn config}, \"axes\": [{\"KEY\": [values] | {\"range\": [a, b, step]}}, "
                "{\"zip\": {\"K1\": [...], \"K2\": [...]}}], \"seeds\": N, \"seed\": S, \"T_per_p\": r}")
      ->required();
  c->add_option("--out", f->out, "output directory (default runs/sweep)");
  c->add_option("--jobs", f->jobs, "parallel runs (default: all cores); results do not depend on it");
  c->add_option("--shard", f->shard, "K/N: run the K-th of N disjoint slices (join them with epinet merge; default 1/1, all)");
  c->add_flag("--resume", f->resume, "reuse the runs a sweep into the same --out finished, interrupted or complete (verified: same grid, build and shard)");
  c->add_flag("--force", f->force, "replace the sweep already in --out");
  c->add_flag("--keep-runs", f->keep_runs, "also keep each run's learn output in DIR/runs/ID/");
  c->add_flag("--isolate", f->isolate,
              "run each point in its own epinet learn process and record its peak RSS (timing.csv peak_rss_kb)");
  c->add_flag("--dry-run", f->dry_run, "print the number of runs and an estimated cost; write nothing");
  c->add_flag("--no-plot", f->no_plot, "do not run scripts/plot_sweep.py");
  c->add_flag("--fail-on-failed-run", f->fail_on_failed_run,
              "exit 3 when a run did not converge (default: exit 0 once the grid ran; runs.csv holds the statuses)");
  c->add_flag("--quiet", f->quiet, "no progress bar and no summary on success");
  c->add_flag("--slurm", f->slurm, "write DIR/slurm/ (a job array of --shards tasks and a merge job) instead of running");
  c->add_flag("--submit", f->submit, "with --slurm: submit both with sbatch and print the job ids");
  c->add_option("--shards", f->shards, "with --slurm: the number of array tasks (shards; no default, required)");
  c->add_option("--throttle", f->throttle, "with --slurm: at most M array tasks at once (--array=1-N%M; default: no limit)");
  c->add_option("--cpus", f->cpus, "with --slurm: --cpus-per-task of each array task (its --jobs; default 1)");
  c->add_option("--partition", f->partition, "with --slurm: the partition (default: the cluster's)");
  c->add_option("--time", f->time, "with --slurm: time limit per task (default 01:00:00)");
  c->add_option("--mem", f->mem, "with --slurm: memory per task (default 2G)");
  return {c, [f] { return DoSweep(*f); }};
}

}  // namespace epinet
