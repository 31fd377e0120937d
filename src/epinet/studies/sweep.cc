#include "epinet/studies/sweep.h"

#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "epinet/backends/mujoco_backend.h"
#include "epinet/core/hash.h"
#include "epinet/core/io.h"
#include "epinet/core/paths.h"
#include "epinet/core/strict.h"
#include "epinet/core/subprocess.h"
#include "epinet/core/version.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/mujoco/model.h"
#include "epinet/studies/runner.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr size_t kMaxRuns = 1000000;
// Seconds per unit of T·p² of one iteration (the regression's QR dominates): n = 40 at T = 2p
// (p = 3570) takes about 1.05 s an iteration on the 2-core reference machine (docs/benchmarks.md).
constexpr double kSecondsPerTp2 = 1.15e-11;

// The FNV-1a basis the grid digest and the seeds of a sweep are defined with (core/hash.h): one
// digit short of the standard 14695981039346656037. Every published sweep's seeds and digests
// depend on it, so it stays.
constexpr std::uint64_t kSweepHashBasis = 1469598103934665603ULL;

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// "n=4, T=100" for messages.
std::string PointLabel(const json& values, const std::vector<std::string>& columns) {
  std::string s;
  for (const auto& c : columns) s += (s.empty() ? "" : ", ") + c + "=" + values[c].dump();
  return s.empty() ? "(the base)" : s;
}

bool CellSafe(const json& x) {
  if (x.is_string()) return x.get<std::string>().find_first_of(",\"\n\r") == std::string::npos;
  if (!x.is_structured()) return true;
  for (const auto& [k, v] : x.items())
    if ((x.is_object() && !CellSafe(json(k))) || !CellSafe(v)) return false;
  return true;
}

// The values of one axis entry: a non-empty list, or {"range": [start, stop(, step)]}
// (integers; stop included when the steps reach it exactly).
std::vector<json> AxisValues(const json& v, const std::string& key, const std::string& where) {
  auto fail = [&](const std::string& m) -> void { throw ConfigError(where + ": axis \"" + key + "\": " + m); };
  std::vector<json> out;
  if (v.is_array()) {
    if (v.empty()) fail("empty list of values");
    for (const auto& x : v) {
      // Every value becomes a CSV cell (SweepCell): no text that would split or quote it.
      if (!CellSafe(x)) fail("value " + x.dump() + " holds a comma, a quote or a line break, which a CSV cell cannot");
      out.push_back(x);
    }
    return out;
  }
  if (!v.is_object() || v.size() != 1 || !v.contains("range"))
    fail("values must be a non-empty list or {\"range\": [start, stop, step]}, got " + v.dump());
  const json& r = v["range"];
  if (!r.is_array() || r.size() < 2 || r.size() > 3) fail("\"range\" must be [start, stop] or [start, stop, step]");
  for (const auto& x : r)
    if (!x.is_number_integer()) fail("\"range\" takes integers, got " + x.dump());
  for (const auto& x : r)
    if (x.is_number_unsigned() && x.get<unsigned long long>() > 9223372036854775807ULL)
      fail("\"range\" takes integers of at most 2^63 - 1, got " + x.dump());
  const long long a = r[0].get<long long>(), b = r[1].get<long long>(), step = r.size() == 3 ? r[2].get<long long>() : 1;
  if (step == 0) fail("\"range\" step must not be 0");
  // The count before any value is made, in 128 bits: stop - start overflows 64 at the extremes.
  __extension__ typedef __int128 Wide;
  const Wide span = static_cast<Wide>(b) - a;
  if (span / step < 0 || (b != a && (span > 0) != (step > 0)))
    fail("\"range\" " + r.dump() + " is empty (the step leads away from stop)");
  if (span / step + 1 > static_cast<Wide>(kMaxRuns))
    fail("\"range\" has more than " + std::to_string(kMaxRuns) + " values");
  const long long count = static_cast<long long>(span / step + 1);
  for (long long k = 0; k < count; ++k) out.push_back(static_cast<long long>(a + static_cast<Wide>(k) * step));
  return out;
}

void CheckKey(const std::string& key, const std::string& where) {
  if (key.empty()) throw ConfigError(where + ": an axis key must not be empty");
  for (const auto& seg : Split(key, '.'))
    if (seg.empty()) throw ConfigError(where + ": axis key \"" + key + "\" has an empty part");
}

// Sets `value` at the dotted `key` of `j`, creating objects on the way.
void SetPath(json& j, const std::string& key, const json& value, const std::string& where) {
  json* at = &j;
  const std::vector<std::string> parts = Split(key, '.');
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    json& next = (*at)[parts[i]];
    if (next.is_null()) next = json::object();
    if (!next.is_object())
      throw ConfigError(where + ": axis \"" + key + "\": \"" + parts[i] + "\" is " + next.dump() + " in the base, not an object");
    at = &next;
  }
  (*at)[parts.back()] = value;
}

Settings ResolvePoint(const json& j, bool allow_underdetermined) {
  Config c = ConfigFromJson(j);
  ApplyModelRules(c, false);  // as `epinet learn --config FILE`
  ResolveOptions options;
  options.allow_underdetermined = allow_underdetermined;
  return Resolve(c, options);
}

std::string Num(double v) { return CsvNumber(v); }

double RegressionBytes(const Settings& s) {
  // The estimate Resolve checks against the memory limit (settings.cc): the rows × p regression
  // twice (Φ and the QR's copy) and four p × p terms.
  const double p = s.feature_count();
  return 2.0 * s.T * p * sizeof(double) + 4.0 * p * p * sizeof(double);
}

struct Measured {
  std::string status;
  long long iterations = 0, samples = 0;
  double W_rel_err = 0, J_ratio = 0, wall_s = 0, learn_s = 0;
  bool task_success = false;
  long long peak_rss_kb = -1;
};

double JsonReal(const json& v) {
  // result.json writes a non-finite number as null: those are the infinite errors of a run that
  // did not end admissible.
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::infinity();
}

// One run in its own `epinet learn` process: the same job through its command line, with the
// child's peak resident set size from wait4.
Measured RunIsolated(const SweepRun& r, const std::string& scratch, const std::string& self,
                     const std::string& keep_dir) {
  const std::string cfg = scratch + "/" + std::to_string(r.id) + ".json";
  const std::string out = scratch + "/" + std::to_string(r.id) + ".out";
  std::error_code ec;
  fs::remove_all(out, ec);
  WriteFileAtomic(cfg, r.config.dump(2) + "\n");
  const ProcessResult p = RunProcess({self, "learn", "--config", cfg, "--out", out, "--quiet"}, /*capture=*/true);
  if (!p.started || p.exit_code != 0)
    throw std::runtime_error("epinet learn of run " + std::to_string(r.id) + " failed: " +
                             (p.started ? LastLine(p.output) : p.error));
  const json res = ReadJsonFile(out + "/result.json");
  Measured m;
  m.status = res["status"].get<std::string>();
  m.iterations = res["iterations"].get<long long>();
  m.W_rel_err = JsonReal(res["W_rel_err"]);
  m.J_ratio = JsonReal(res["J_ratio"]);
  m.task_success = res["task_success"].get<bool>();
  m.wall_s = res["wall_s"].get<double>();
  m.learn_s = res["learn_s"].get<double>();
  std::ifstream csv(out + "/iterations.csv");
  std::string line;
  std::getline(csv, line);
  while (std::getline(csv, line)) {
    const auto f = Split(line, ',');
    if (f.size() > 2) m.samples += std::stoll(f[2]);
  }
  m.peak_rss_kb = p.max_rss_kb;
  if (!keep_dir.empty()) {
    fs::remove_all(keep_dir, ec);
    fs::rename(out, keep_dir);
  }
  fs::remove_all(out, ec);
  fs::remove(cfg, ec);
  return m;
}

Measured RunInProcess(const SweepRun& r, const std::string& keep_dir) {
  const LearnReport rep = RunLearn(r.settings);
  Measured m;
  m.status = ToString(rep.learn.status);
  m.iterations = rep.learn.iterations;
  for (const auto& h : rep.learn.history) m.samples += h.samples;
  m.W_rel_err = rep.W_rel_err;
  m.J_ratio = rep.J_ratio;
  m.task_success = rep.task.success;
  m.wall_s = rep.wall_s;
  m.learn_s = rep.learn.wall_s;
  if (!keep_dir.empty()) {
    const std::string tmp = keep_dir + ".tmp";
    std::error_code ec;
    fs::remove_all(tmp, ec);
    WriteLearnOutputs(tmp, rep);
    fs::remove_all(keep_dir, ec);
    fs::rename(tmp, keep_dir);
  }
  return m;
}

// A finished run's rows: one in runs.csv, one in timing.csv (without the run id).
TableRows Rows(const SweepRun& r, const Schemas& schemas, const Measured& m) {
  const Settings& s = r.settings;
  std::map<std::string, std::string> cells = {
      {"replicate", std::to_string(r.replicate)},
      {"seed", std::to_string(s.seed)},
      {"status", m.status},
      {"iterations", std::to_string(m.iterations)},
      {"W_rel_err", Num(m.W_rel_err)},
      {"J_ratio", Num(m.J_ratio)},
      {"task_success", m.task_success ? "1" : "0"},
      {"samples", std::to_string(m.samples)},
      {"p", std::to_string(s.feature_count())},
      {"T", std::to_string(s.T)},
      {"regression_bytes", Num(RegressionBytes(s))}};
  // An axis column holds the value as the grid gives it ("seed" and "T" on an axis included).
  for (const auto& [column, value] : r.values.items()) cells[column] = SweepCell(value);
  const std::map<std::string, std::string> timing = {
      {"wall_s", Num(m.wall_s)},
      {"learn_s", Num(m.learn_s)},
      {"s_per_iteration", Num(m.iterations > 0 ? m.learn_s / static_cast<double>(m.iterations) : std::nan(""))},
      {"peak_rss_kb", m.peak_rss_kb >= 0 ? std::to_string(m.peak_rss_kb) : std::string("nan")}};
  return {{"runs", {schemas.at("runs").Row(cells)}}, {"timing", {schemas.at("timing").Row(timing)}}};
}

std::string BuildTag() { return version() + " " + git_commit(); }

// Whether the finished sweep in `out` is of this grid, this build and this shard: then --resume
// takes its runs (its journal's records); a set of another grid, build or shard is redone.
bool FinishedSetMatches(const std::string& out, const SweepPlan& plan, int shard_index, int shard_count) {
  std::error_code ec;
  if (!fs::is_regular_file(out + "/manifest.json", ec)) return false;
  try {
    const json m = ReadJsonFile(out + "/manifest.json");
    return m.value("kind", "") == "sweep" && m.value("grid_digest", "") == plan.digest &&
           m.value("version", "") + " " + m.value("git_commit", "") == BuildTag() &&
           m.value("shard_index", -1) == shard_index && m.value("shard_count", -1) == shard_count;
  } catch (const std::exception&) {
    return false;  // not a manifest this build can read: redo the runs
  }
}

}  // namespace

std::string SweepCell(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_array()) {
    std::string s;
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ";" : "") + SweepCell(v[i]);
    return s;
  }
  // An object (e.g. a whole "lesion"): its compact JSON without quotes, ';' for ','.
  std::string s = v.dump();
  std::replace(s.begin(), s.end(), ',', ';');
  s.erase(std::remove(s.begin(), s.end(), '"'), s.end());
  return s;
}

std::uint64_t SweepSeed(std::uint64_t grid_seed, const json& values, int replicate) {
  // FNV-1a of the grid seed, the replicate and the point's canonical text (keys sorted), folded
  // to 31 bits so the seed is an ordinary, printable config value.
  const std::uint64_t h =
      Fnv1a64(std::to_string(grid_seed) + "|" + std::to_string(replicate) + "|" + values.dump(), kSweepHashBasis);
  return (h ^ (h >> 31)) & 0x7fffffffULL;
}

std::string SweepJournalFingerprint(const SweepPlan& plan) {
  return ContentHash("epinet sweep journal 1|" + version() + "|" + git_commit() + "|" + plan.digest);
}

SweepPlan PlanSweep(const json& grid, const std::string& where) {
  auto fail = [&](const std::string& m) -> void { throw ConfigError(where + ": " + m); };
  if (!grid.is_object()) fail("a grid must be a JSON object with \"base\" and \"axes\"");
  static const std::set<std::string> top = {"base", "axes", "seeds", "seed", "T_per_p"};
  for (const auto& [k, v] : grid.items()) {
    (void)v;
    if (!top.count(k)) fail("unknown grid key \"" + k + "\" (known: T_per_p, axes, base, seed, seeds)");
  }
  SweepPlan plan;
  plan.grid = grid;
  plan.digest = Hex16(Fnv1a64(grid.dump(), kSweepHashBasis));
  const json base = grid.contains("base") ? grid["base"] : json::object();
  if (!base.is_object()) fail("\"base\" must be a JSON object (a learn config)");
  if (grid.contains("seeds")) {
    const json& s = grid["seeds"];
    if (!s.is_number_integer() || s.get<long long>() < 1 || s.get<long long>() > 100000)
      fail("\"seeds\" must be an integer in [1, 100000], got " + s.dump());
    plan.seeds = static_cast<int>(s.get<long long>());
  }
  if (grid.contains("seed")) {
    const json& s = grid["seed"];
    if (!s.is_number_integer() || s.get<long long>() < 0) fail("\"seed\" must be a non-negative integer, got " + s.dump());
    plan.seed = s.get<std::uint64_t>();
  }
  double T_per_p = 0;
  if (grid.contains("T_per_p")) {
    const json& r = grid["T_per_p"];
    if (!r.is_number() || !std::isfinite(r.get<double>()) || !(r.get<double>() > 0) || r.get<double>() > 1000)
      fail("\"T_per_p\" must be a number in (0, 1000], got " + r.dump());
    T_per_p = r.get<double>();
  }
  if (!grid.contains("axes")) fail("missing key \"axes\" (a list of axes; [] for the base alone)");
  const json& axes = grid["axes"];
  if (!axes.is_array()) fail("\"axes\" must be a list of axes, e.g. [{\"n\": [2, 4]}, {\"zip\": {...}}]");

  // Each axis: its columns and, per value index, the column values.
  struct Axis {
    std::vector<std::string> keys;
    std::vector<std::vector<json>> values;  // [key][index]
    size_t size = 0;
  };
  std::vector<Axis> list;
  std::set<std::string> seen;
  auto add_key = [&](const std::string& key) {
    CheckKey(key, where);
    if (key == "zip") fail("\"zip\" must hold an object of keys");
    for (const auto& s : seen) {
      if (s == key) fail("axis \"" + key + "\" is given twice");
      if (s.rfind(key + ".", 0) == 0 || key.rfind(s + ".", 0) == 0)
        fail("axes \"" + s + "\" and \"" + key + "\" overlap (one is inside the other)");
    }
    seen.insert(key);
    plan.columns.push_back(key);
  };
  for (size_t a = 0; a < axes.size(); ++a) {
    const json& e = axes[a];
    if (!e.is_object() || e.size() != 1)
      fail("axes[" + std::to_string(a) + "] must be an object with one key (a config key or \"zip\"), got " + e.dump());
    Axis ax;
    const std::string key = e.begin().key();
    const json& v = e.begin().value();
    if (key == "zip") {
      if (!v.is_object() || v.empty()) fail("axes[" + std::to_string(a) + "]: \"zip\" must be a non-empty object {key: values}");
      std::string first;
      for (const auto& [k, vals] : v.items()) {
        add_key(k);
        ax.keys.push_back(k);
        ax.values.push_back(AxisValues(vals, k, where));
        if (first.empty()) {
          first = k;
          ax.size = ax.values.back().size();
        } else if (ax.values.back().size() != ax.size) {
          fail("zipped axes \"" + first + "\" (" + std::to_string(ax.size) + " values) and \"" + k + "\" (" +
               std::to_string(ax.values.back().size()) + " values) differ in length");
        }
      }
    } else {
      add_key(key);
      ax.keys.push_back(key);
      ax.values.push_back(AxisValues(v, key, where));
      ax.size = ax.values.back().size();
    }
    list.push_back(std::move(ax));
  }
  size_t points = 1;
  for (const auto& ax : list) {
    points *= ax.size;
    if (points * plan.seeds > kMaxRuns) fail("the grid has more than " + std::to_string(kMaxRuns) + " runs");
  }
  const bool explicit_seed = seen.count("seed") || base.contains("seed");
  if (explicit_seed && plan.seeds > 1)
    fail("\"seeds\": " + std::to_string(plan.seeds) +
         " derives each run's seed, but \"seed\" is also given in the base or on an axis: use one of the two");
  const bool T_given = seen.count("T") || base.contains("T");
  if (T_per_p > 0 && T_given) fail("\"T_per_p\" sets T from p, but \"T\" is also given in the base or on an axis");

  std::vector<size_t> idx(list.size(), 0);
  for (size_t pt = 0; pt < points; ++pt) {
    json values = json::object(), config = base;
    for (size_t a = 0; a < list.size(); ++a)
      for (size_t k = 0; k < list[a].keys.size(); ++k) {
        values[list[a].keys[k]] = list[a].values[k][idx[a]];
        SetPath(config, list[a].keys[k], list[a].values[k][idx[a]], where);
      }
    Settings s;
    try {
      if (T_per_p > 0) {
        const int p = ResolvePoint(config, true).feature_count();
        config["T"] = std::max<long long>(1, std::llround(T_per_p * p));
      }
      s = ResolvePoint(config, false);
    } catch (const ConfigError& e) {
      fail("point " + PointLabel(values, plan.columns) + ": " + e.what());
    }
    for (int r = 0; r < plan.seeds; ++r) {
      SweepRun run;
      run.id = plan.runs.size();
      run.point = pt;
      run.replicate = r;
      run.values = values;
      run.config = config;
      run.settings = s;
      if (!explicit_seed) {
        run.settings.seed = SweepSeed(plan.seed, values, r);
        run.config["seed"] = run.settings.seed;
      }
      plan.runs.push_back(std::move(run));
    }
    // The odometer: the last axis varies fastest.
    for (size_t a = list.size(); a-- > 0;) {
      if (++idx[a] < list[a].size) break;
      idx[a] = 0;
    }
  }
  // Every MuJoCo model the runs use is loaded, mapped and linearised here once, as its runs will
  // do: a bad model (a non-finite attribute, an unknown joint, no equilibrium) exits 2 before any
  // run, not as a failed run after others finished.
  std::set<std::string> checked;
  for (const SweepRun& run : plan.runs) {
    const Settings& s = run.settings;
    if (s.backend != BackendKind::kMujoco) continue;
    if (!checked.insert(json{s.plant, s.model, s.joints, s.actuators, s.keyframe, s.dt}.dump()).second) continue;
    try {
      const MujocoBackend backend(s);
    } catch (const ConfigError& e) {
      fail("point " + PointLabel(run.values, plan.columns) + ": " + e.what());
    }
  }
  return plan;
}

SweepPlan PlanSweepFile(const std::string& path) {
  std::error_code ec;
  if (path.empty()) throw ConfigError("the grid file name must not be empty");
  if (!fs::is_regular_file(path, ec)) throw ConfigError("cannot read grid file " + path + " (no such regular file)");
  return PlanSweep(ReadJsonFile(path), path);
}

SweepOutcome RunSweep(const SweepPlan& plan, const SweepOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const Schemas schemas = SweepSchemas(plan.columns);
  EnsureDirectory(o.staging);
  if (o.keep_runs) EnsureDirectory(o.staging + "/runs");
  const std::string scratch = o.staging + "/scratch";  // --isolate's configs and learn outputs
  if (o.isolate) EnsureDirectory(scratch);
  CountMujocoWarnings();  // diverging runs on MuJoCo warn; the runs detect divergence themselves
  // This program, for --isolate: its children run the same build as the sweep does.
  const std::string self = o.isolate ? fs::read_symlink("/proc/self/exe").string() : "";
  std::vector<PlannedRun> runs;
  for (const SweepRun& r : plan.runs)
    runs.push_back({"sweep", "run " + std::to_string(r.id), PointLabel(r.values, plan.columns), [&, &r = r] {
                      const std::string keep = o.keep_runs ? o.staging + "/runs/" + std::to_string(r.id) : "";
                      return Rows(r, schemas, o.isolate ? RunIsolated(r, scratch, self, keep) : RunInProcess(r, keep));
                    }});
  RunnerOptions ro;
  ro.dir = o.staging;
  ro.fingerprint = SweepJournalFingerprint(plan);
  // --resume also takes the runs of the finished set in --out (a sweep resumed after it had
  // finished, or killed while replacing the set).
  if (o.resume && FinishedSetMatches(o.out, plan, o.shard_index, o.shard_count))
    ro.imports.push_back(o.out + "/" + kJournalFile);
  ro.schemas = &schemas;
  ro.shard_index = o.shard_index;
  ro.shard_count = o.shard_count;
  ro.pool = {"sweep", o.jobs, o.progress};
  // A record is a run's two rows; with --keep-runs its learn output must be there too, in the
  // unfinished set or in the finished one (then it is copied over).
  ro.adopt = [&](size_t i, const TableRows& rows) {
    if (rows.size() != 2 || rows.at("runs").size() != 1 || rows.at("timing").size() != 1) return false;
    if (!o.keep_runs) return true;
    const std::string kept = "/runs/" + std::to_string(i);
    std::error_code ec;
    if (fs::is_regular_file(o.staging + kept + "/result.json", ec)) return true;
    if (!fs::is_regular_file(o.out + kept + "/result.json", ec)) return false;
    fs::remove_all(o.staging + kept, ec);
    fs::copy(o.out + kept, o.staging + kept, fs::copy_options::recursive);
    return true;
  };
  size_t rejected = 0;  // records found but not taken: damaged, of another grid or build, incomplete
  ro.on_resume = [&](const RunnerOutcome& so_far) {
    rejected = so_far.refused + so_far.journal.corrupt + so_far.journal.mismatch;
    if (o.resume && o.progress)
      std::fprintf(stderr, "sweep: --resume: %zu of %zu runs already finished%s\n", so_far.resumed, so_far.mine.size(),
                   rejected ? (", " + std::to_string(rejected) + " finished by another grid or build are redone").c_str()
                            : "");
  };
  const RunnerOutcome out = RunJournaled(runs, ro);
  std::error_code ec;
  fs::remove_all(scratch, ec);
  if (o.keep_runs) {  // the kept runs of this set alone (an adopted partial may hold others')
    std::set<std::string> ids;
    for (size_t i : out.mine) ids.insert(std::to_string(i));
    std::vector<fs::path> stale;
    for (const auto& e : fs::directory_iterator(o.staging + "/runs", ec))
      if (!ids.count(e.path().filename().string())) stale.push_back(e.path());
    for (const fs::path& p : stale) fs::remove_all(p, ec);
  }

  SweepOutcome outcome;
  outcome.runs = out.mine.size();
  outcome.resumed = out.resumed;
  outcome.rejected = rejected;
  const size_t status = schemas.at("runs").Index("status");
  for (size_t i : out.mine)
    if (Split(out.results[i].at("runs").front(), ',')[status] != "converged") ++outcome.failed;
  WriteFileAtomic(o.staging + "/grid.json", plan.grid.dump(2) + "\n");
  outcome.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  TableSetSpec spec;
  spec.dir = o.staging;
  spec.schemas = &schemas;
  spec.fixed_tables = {"runs", "timing"};
  spec.runs_total = plan.runs.size();
  spec.shard_index = o.shard_index;
  spec.shard_count = o.shard_count;
  json& m = spec.fields;
  m["kind"] = "sweep";
  m["grid"] = plan.grid;
  m["grid_digest"] = plan.digest;
  m["columns"] = plan.columns;
  m["seeds"] = plan.seeds;
  m["headers"] = {{"runs", schemas.at("runs").Header()}, {"timing", schemas.at("timing").Header()}};
  m["runs_failed"] = outcome.failed;
  m["resumed"] = outcome.resumed;
  m["resume_rejected"] = outcome.rejected;
  m["isolate"] = o.isolate;
  m["wall_s"] = outcome.wall_s;
  m["journal"] = kJournalFile;
  WriteTableSet(spec, out.results, out.mine);
  return outcome;
}

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

void WriteSweepSummary(const std::string& dir) {
  const json m = ReadJsonFile(dir + "/manifest.json");
  const std::vector<std::string> columns = m.at("columns").get<std::vector<std::string>>();
  std::ifstream in(dir + "/runs.csv", std::ios::binary);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = Split(line, ',');
  auto col = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw ConfigError(dir + "/runs.csv: no column \"" + name + "\"");
    return static_cast<size_t>(it - header.begin());
  };
  const size_t c_status = col("status"), c_task = col("task_success");
  const std::vector<std::string> metrics = {"iterations", "W_rel_err", "J_ratio", "samples"};
  std::vector<size_t> c_metric;
  for (const auto& n : metrics) c_metric.push_back(col(n));
  struct Group {
    std::vector<std::string> key;
    int runs = 0, converged = 0, task = 0;
    std::map<std::string, int> failed;
    std::vector<std::vector<double>> values;
  };
  std::vector<Group> groups;
  std::map<std::vector<std::string>, size_t> index;
  while (std::getline(in, line)) {
    const auto f = Split(line, ',');
    if (f.size() != header.size()) throw ConfigError(dir + "/runs.csv: a row has " + std::to_string(f.size()) + " fields");
    std::vector<std::string> key(f.begin() + 1, f.begin() + 1 + static_cast<long>(columns.size()));
    auto [it, fresh] = index.emplace(key, groups.size());
    if (fresh) {
      groups.push_back({key, 0, 0, 0, {}, std::vector<std::vector<double>>(metrics.size())});
    }
    Group& g = groups[it->second];
    ++g.runs;
    g.task += f[c_task] == "1";
    if (f[c_status] == "converged") {
      ++g.converged;
      for (size_t k = 0; k < metrics.size(); ++k) g.values[k].push_back(std::strtod(f[c_metric[k]].c_str(), nullptr));
    } else {
      ++g.failed[f[c_status]];
    }
  }
  std::ostringstream out;
  for (const auto& c : columns) out << c << ',';
  out << "runs,converged,failed,failed_statuses,task_success";
  for (const auto& n : metrics) out << ',' << n << "_median," << n << "_min," << n << "_max";
  out << '\n';
  for (const Group& g : groups) {
    for (const auto& k : g.key) out << k << ',';
    std::string st;
    for (const auto& [s, n] : g.failed) st += (st.empty() ? "" : ";") + s + ":" + std::to_string(n);
    out << g.runs << ',' << g.converged << ',' << g.runs - g.converged << ',' << st << ',' << g.task;
    for (const auto& v : g.values) {
      if (v.empty()) out << ",nan,nan,nan";
      else out << ',' << Num(Median(v)) << ',' << Num(*std::min_element(v.begin(), v.end())) << ','
               << Num(*std::max_element(v.begin(), v.end()));
    }
    out << '\n';
  }
  WriteFileAtomic(dir + "/summary.csv", out.str());
}

std::string MakeSweepFigures(const std::string& dir) { return RunScript("plot_sweep.py", dir); }

std::string SweepDryRun(const SweepPlan& plan, int shard_index, int shard_count, int jobs) {
  size_t mine = 0;
  double per_iter_total = 0, bound = 0, largest = 0;
  const SweepRun* big = nullptr;
  for (const SweepRun& r : plan.runs) {
    if (!InShard(r.id, shard_index, shard_count)) continue;
    ++mine;
    const double p = r.settings.feature_count();
    const double s = kSecondsPerTp2 * r.settings.T * p * p;
    per_iter_total += s;
    bound += s * r.settings.max_iter;
    if (s > largest) {
      largest = s;
      big = &r;
    }
  }
  const size_t points = plan.runs.empty() ? 0 : plan.runs.back().point + 1;
  const int threads = PoolJobs(jobs);
  char b[1024];
  std::string text;
  std::snprintf(b, sizeof b, "epinet sweep: %zu runs (%zu points x %d seeds)", plan.runs.size(), points, plan.seeds);
  text += b;
  if (shard_count > 1) {
    std::snprintf(b, sizeof b, "; shard %d/%d runs %zu of them", shard_index + 1, shard_count, mine);
    text += b;
  }
  text += "\n";
  if (big) {
    std::snprintf(b, sizeof b,
                  "  largest run: %s (p = %d, T = %d): T*p^2 = %.3g, about %.3g s per iteration\n",
                  PointLabel(big->values, plan.columns).c_str(), big->settings.feature_count(), big->settings.T,
                  big->settings.T * std::pow(double(big->settings.feature_count()), 2), largest);
    text += b;
  }
  std::snprintf(b, sizeof b,
                "  estimate: %.3g s of compute at 10 iterations a run (%.3g s at each run's max_iter), "
                "about %.3g s on %d jobs\n"
                "  (%.3g s per unit of T*p^2 per iteration, the regression's cost measured on a 2-core machine; "
                "small runs are dominated by overheads)\n",
                10 * per_iter_total, bound, 10 * per_iter_total / std::min<double>(threads, std::max<size_t>(1, mine)),
                threads, kSecondsPerTp2);
  text += b;
  return text;
}

std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void WriteSlurmScripts(const SlurmOptions& o) {
  const std::string d = o.staging;
  EnsureDirectory(d + "/logs");
  WriteFileAtomic(d + "/grid.json", o.grid_text);
  const std::string slurm = o.out + "/slurm";
  const std::string N = std::to_string(o.shards);
  auto common = [&](std::ostringstream& s) {
    s << "#SBATCH --time=" << o.time << "\n#SBATCH --mem=" << o.mem << "\n";
    if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  };
  std::ostringstream a;
  a << "#!/bin/bash\n"
    << "# epinet sweep on Slurm: one array task per shard (docs/sweeps.md). Submit with submit.sh, or\n"
    << "#   array=$(sbatch --parsable array.sbatch) && sbatch --dependency=afterok:${array%%;*} merge.sbatch\n"
    << "#SBATCH --job-name=epinet-sweep\n"
    << "#SBATCH --array=1-" << N << (o.throttle > 0 ? "%" + std::to_string(o.throttle) : "") << "\n"
    << "#SBATCH --output=" << slurm << "/logs/shard_%A_%a.out\n"
    << "#SBATCH --cpus-per-task=" << o.cpus << "\n"
    << "#SBATCH --requeue\n";
  common(a);
  a << "set -euo pipefail\n"
    << "K=$((SLURM_ARRAY_TASK_ID))\n"
    << "# --resume: a preempted or requeued task redoes only the runs it had not finished.\n"
    << "exec " << ShellQuote(o.epinet) << " sweep " << ShellQuote(slurm + "/grid.json") << " --out "
    << ShellQuote(o.out + "/shards/") << "\"$K\" --shard \"$K/" << N << "\" --resume --quiet --jobs " << o.cpus
    << (o.keep_runs ? " --keep-runs" : "") << (o.isolate ? " --isolate" : "") << "\n";
  WriteFileAtomic(d + "/array.sbatch", a.str());
  std::ostringstream m;
  m << "#!/bin/bash\n"
    << "# Joins the shards once every array task has completed (submitted with --dependency=afterok).\n"
    << "#SBATCH --job-name=epinet-sweep-merge\n"
    << "#SBATCH --output=" << slurm << "/logs/merge_%j.out\n"
    << "#SBATCH --cpus-per-task=1\n";
  common(m);
  m << "set -euo pipefail\n"
    << "shards=()\n"
    << "for k in $(seq 1 " << N << "); do shards+=(" << ShellQuote(o.out + "/shards/") << "\"$k\"); done\n"
    << "exec " << ShellQuote(o.epinet) << " merge \"${shards[@]}\" --out " << ShellQuote(o.out + "/merged") << "\n";
  WriteFileAtomic(d + "/merge.sbatch", m.str());
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# Submits the array and the merge job that waits for it; prints both job ids.\n"
    << "set -euo pipefail\n"
    << "array=$(sbatch --parsable " << ShellQuote(slurm + "/array.sbatch") << ")\n"
    << "array=${array%%;*}\n"
    << "merge=$(sbatch --parsable --dependency=afterok:\"$array\" " << ShellQuote(slurm + "/merge.sbatch") << ")\n"
    << "echo \"array job $array (" << N << " tasks), merge job ${merge%%;*} (afterok:$array)\"\n";
  WriteFileAtomic(d + "/submit.sh", s.str());
  for (const char* f : {"/array.sbatch", "/merge.sbatch", "/submit.sh"})
    fs::permissions(d + f, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec, fs::perm_options::add);
}

}  // namespace epinet
