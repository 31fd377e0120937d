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
#include "epinet/core/io.h"
#include "epinet/core/paths.h"
#include "epinet/core/strict.h"
#include "epinet/core/subprocess.h"
#include "epinet/core/version.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/mujoco/model.h"
#include "epinet/studies/run_pool.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr size_t kMaxRuns = 1000000;
// Seconds per unit of T·p² of one iteration (the regression's QR dominates): n = 40 at T = 2p
// (p = 3570) takes about 1.05 s an iteration on the 2-core reference machine (docs/benchmarks.md).
constexpr double kSecondsPerTp2 = 1.15e-11;

std::string Hex(std::uint64_t h) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

std::uint64_t Fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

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
  const long long a = r[0].get<long long>(), b = r[1].get<long long>(), step = r.size() == 3 ? r[2].get<long long>() : 1;
  if (step == 0) fail("\"range\" step must not be 0");
  if ((b - a) / step < 0 || (b != a && (b - a > 0) != (step > 0)))
    fail("\"range\" " + r.dump() + " is empty (the step leads away from stop)");
  const long long count = (b - a) / step + 1;
  if (count > static_cast<long long>(kMaxRuns)) fail("\"range\" has more than " + std::to_string(kMaxRuns) + " values");
  for (long long k = 0; k < count; ++k) out.push_back(a + k * step);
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

// A finished run: its runs.csv and timing.csv rows (with the leading run id).
struct RunRows {
  std::string runs, timing;
  bool ok = false;
};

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

RunRows Rows(const SweepRun& r, const SweepPlan& plan, const Measured& m) {
  std::ostringstream row;
  row << r.id;
  for (const auto& c : plan.columns) row << ',' << SweepCell(r.values[c]);
  const Settings& s = r.settings;
  // "seed" and "T" on an axis are their own columns already (the values the run used).
  const bool seed_axis = r.values.contains("seed"), T_axis = r.values.contains("T");
  row << ',' << r.replicate;
  if (!seed_axis) row << ',' << s.seed;
  row << ',' << m.status << ',' << m.iterations << ',' << Num(m.W_rel_err) << ',' << Num(m.J_ratio) << ','
      << (m.task_success ? 1 : 0) << ',' << m.samples << ',' << s.feature_count();
  if (!T_axis) row << ',' << s.T;
  row << ',' << Num(RegressionBytes(s));
  std::ostringstream t;
  t << r.id << ',' << Num(m.wall_s) << ',' << Num(m.learn_s) << ','
    << Num(m.iterations > 0 ? m.learn_s / static_cast<double>(m.iterations) : std::nan("")) << ','
    << (m.peak_rss_kb >= 0 ? std::to_string(m.peak_rss_kb) : std::string("nan"));
  return {row.str(), t.str(), m.status == "converged"};
}

std::string BuildTag() { return version() + " " + git_commit(); }

// The points area: one file per finished run, written atomically, so a kill loses at most the
// runs in progress.
std::string PointFile(const std::string& points, size_t id) { return points + "/" + std::to_string(id) + ".point"; }

std::string PointText(const SweepPlan& plan, const RunRows& rows) {
  return "epinet-sweep-point 1\ngrid " + plan.digest + "\nbuild " + BuildTag() + "\nruns " + rows.runs +
         "\ntiming " + rows.timing + "\n";
}

size_t Fields(const std::string& header) { return static_cast<size_t>(std::count(header.begin(), header.end(), ',')) + 2; }

// Whether `rows` (a runs.csv and a timing.csv line) are complete rows of run `id` of this plan;
// sets rows.ok from the status column.
bool CheckRows(const SweepPlan& plan, size_t id, RunRows& rows) {
  const std::string prefix = std::to_string(id) + ",";
  if (rows.runs.rfind(prefix, 0) != 0 || rows.timing.rfind(prefix, 0) != 0) return false;
  if (Split(rows.runs, ',').size() != Fields(SweepRunsHeader(plan)) ||
      Split(rows.timing, ',').size() != Fields(SweepTimingHeader()))
    return false;
  const auto f = Split(rows.runs, ',');
  const auto h = Split("run," + SweepRunsHeader(plan), ',');
  rows.ok = f[static_cast<size_t>(std::find(h.begin(), h.end(), "status") - h.begin())] == "converged";
  return true;
}

// The rows of the finished sweep in `out`, by run id, where its manifest names this grid, this
// build and this shard and its tables have this plan's headers; else none. (--resume of a
// finished set then recomputes nothing.)
std::map<size_t, RunRows> FinishedSetRows(const std::string& out, const SweepPlan& plan, int shard_index,
                                          int shard_count) {
  std::map<size_t, RunRows> rows;
  std::error_code ec;
  if (!fs::is_regular_file(out + "/manifest.json", ec)) return rows;
  try {
    const json m = ReadJsonFile(out + "/manifest.json");
    if (m.value("kind", "") != "sweep" || m.value("grid_digest", "") != plan.digest ||
        m.value("version", "") + " " + m.value("git_commit", "") != BuildTag() ||
        m.value("shard_index", -1) != shard_index || m.value("shard_count", -1) != shard_count)
      return rows;
  } catch (const std::exception&) {
    return rows;  // not a manifest this build can read: redo the runs
  }
  const auto lines = [&](const std::string& name, const std::string& header) {
    std::vector<std::string> out_lines;
    std::ifstream in(out + "/" + name, std::ios::binary);
    std::string line;
    if (!in || !std::getline(in, line) || line != "run," + header) return out_lines;
    while (std::getline(in, line)) out_lines.push_back(line);
    return out_lines;
  };
  const std::vector<std::string> runs = lines("runs.csv", SweepRunsHeader(plan));
  const std::vector<std::string> timing = lines("timing.csv", SweepTimingHeader());
  if (runs.size() != timing.size()) return rows;
  for (size_t k = 0; k < runs.size(); ++k) {
    RunRows r{runs[k], timing[k], false};
    size_t id = 0;
    try {
      id = static_cast<size_t>(ParseInteger(r.runs.substr(0, r.runs.find(',')), "run id", 0,
                                            static_cast<long long>(plan.runs.size()) - 1));
    } catch (const ConfigError&) {
      continue;  // not a run of this plan
    }
    if (static_cast<int>(id % shard_count) == shard_index && CheckRows(plan, id, r)) rows[id] = r;
  }
  return rows;
}

// A point file that belongs to this grid, this build and run `id`, with complete rows; else
// false (the run is redone).
bool ReadPoint(const std::string& path, const SweepPlan& plan, size_t id, RunRows& rows) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream lines(text);
  std::string l1, l2, l3, l4, l5, extra;
  if (!std::getline(lines, l1) || !std::getline(lines, l2) || !std::getline(lines, l3) || !std::getline(lines, l4) ||
      !std::getline(lines, l5) || std::getline(lines, extra) || text.back() != '\n')
    return false;
  if (l1 != "epinet-sweep-point 1" || l2 != "grid " + plan.digest || l3 != "build " + BuildTag()) return false;
  if (l4.rfind("runs ", 0) != 0 || l5.rfind("timing ", 0) != 0) return false;
  rows.runs = l4.substr(5);
  rows.timing = l5.substr(7);
  return CheckRows(plan, id, rows);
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
  const std::uint64_t h = Fnv1a(std::to_string(grid_seed) + "|" + std::to_string(replicate) + "|" + values.dump());
  return (h ^ (h >> 31)) & 0x7fffffffULL;
}

std::string SweepRunsHeader(const SweepPlan& plan) {
  std::string h;
  for (const auto& c : plan.columns) h += c + ",";
  const auto has = [&](const char* c) { return std::find(plan.columns.begin(), plan.columns.end(), c) != plan.columns.end(); };
  return h + "replicate," + (has("seed") ? "" : "seed,") + "status,iterations,W_rel_err,J_ratio,task_success,samples,p," +
         (has("T") ? "" : "T,") + "regression_bytes";
}

std::string SweepTimingHeader() { return "wall_s,learn_s,s_per_iteration,peak_rss_kb"; }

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
  plan.digest = Hex(Fnv1a(grid.dump()));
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
  return plan;
}

SweepPlan PlanSweepFile(const std::string& path) {
  std::error_code ec;
  if (path.empty()) throw ConfigError("the grid file name must not be empty");
  if (!fs::is_regular_file(path, ec)) throw ConfigError("cannot read grid file " + path + " (no such regular file)");
  return PlanSweep(ReadJsonFile(path), path);
}

std::string SweepPointsDir(const std::string& out) {
  const fs::path abs = fs::absolute(out).lexically_normal();
  fs::path p = abs;
  if (!p.has_filename()) p = p.parent_path();
  return (p.parent_path() / ("." + p.filename().string() + ".sweep-points")).string();
}

SweepOutcome RunSweep(const SweepPlan& plan, const SweepOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<size_t> mine;
  for (size_t i = 0; i < plan.runs.size(); ++i)
    if (static_cast<int>(i % o.shard_count) == o.shard_index) mine.push_back(i);
  const std::string points = SweepPointsDir(o.out);
  std::error_code ec;
  if (!o.resume) fs::remove_all(points, ec);
  EnsureDirectory(points);
  if (o.keep_runs) EnsureDirectory(points + "/runs");
  if (o.isolate) EnsureDirectory(points + "/scratch");

  SweepOutcome outcome;
  outcome.runs = mine.size();
  std::vector<RunRows> rows(plan.runs.size());
  std::vector<size_t> todo;
  // --resume takes a run from its point file (an interrupted sweep) or from the finished set in
  // --out (a sweep resumed after it had finished, or killed while replacing the set).
  const std::map<size_t, RunRows> finished =
      o.resume ? FinishedSetRows(o.out, plan, o.shard_index, o.shard_count) : std::map<size_t, RunRows>{};
  for (size_t i : mine) {
    const std::string kept = "/runs/" + std::to_string(i);
    bool have = false;
    if (o.resume) {
      const bool point = fs::exists(PointFile(points, i), ec);
      have = point && ReadPoint(PointFile(points, i), plan, i, rows[i]) &&
             (!o.keep_runs || fs::is_regular_file(points + kept + "/result.json", ec));
      if (point && !have) ++outcome.rejected;
      const auto f = finished.find(i);
      if (!have && f != finished.end() &&
          (!o.keep_runs || fs::is_regular_file(o.out + kept + "/result.json", ec))) {
        rows[i] = f->second;
        if (o.keep_runs) {
          fs::remove_all(points + kept, ec);
          fs::copy(o.out + kept, points + kept, fs::copy_options::recursive);
        }
        have = true;
      }
    }
    if (have) ++outcome.resumed;
    else todo.push_back(i);
  }
  if (o.resume && o.progress)
    std::fprintf(stderr, "sweep: --resume: %zu of %zu runs already finished%s\n", outcome.resumed, mine.size(),
                 outcome.rejected ? (", " + std::to_string(outcome.rejected) +
                                     " finished by another grid or build are redone").c_str()
                                  : "");
  CountMujocoWarnings();  // diverging runs on MuJoCo warn; the runs detect divergence themselves
  // This program, for --isolate: its children run the same build as the sweep does.
  const std::string self = o.isolate ? fs::read_symlink("/proc/self/exe").string() : "";
  const std::vector<std::string> errors = RunPool(todo.size(), {"sweep", o.jobs, o.progress}, [&](size_t k) {
    const SweepRun& r = plan.runs[todo[k]];
    const std::string keep = o.keep_runs ? points + "/runs/" + std::to_string(r.id) : "";
    const Measured m = o.isolate ? RunIsolated(r, points + "/scratch", self, keep) : RunInProcess(r, keep);
    rows[r.id] = Rows(r, plan, m);
    WriteFileAtomic(PointFile(points, r.id), PointText(plan, rows[r.id]));
    return "run " + std::to_string(r.id);
  });
  for (size_t k = 0; k < todo.size(); ++k)
    if (!errors[k].empty())
      throw std::runtime_error("run " + std::to_string(todo[k]) + " (" +
                               PointLabel(plan.runs[todo[k]].values, plan.columns) + "): " + errors[k] +
                               " (finished runs are kept: rerun with --resume)");

  std::ostringstream runs_csv, timing_csv;
  runs_csv << "run," << SweepRunsHeader(plan) << '\n';
  timing_csv << "run," << SweepTimingHeader() << '\n';
  for (size_t i : mine) {
    runs_csv << rows[i].runs << '\n';
    timing_csv << rows[i].timing << '\n';
    if (!rows[i].ok) ++outcome.failed;
  }
  EnsureDirectory(o.staging);
  WriteFileAtomic(o.staging + "/runs.csv", runs_csv.str());
  WriteFileAtomic(o.staging + "/timing.csv", timing_csv.str());
  WriteFileAtomic(o.staging + "/grid.json", plan.grid.dump(2) + "\n");
  if (o.keep_runs) fs::rename(points + "/runs", o.staging + "/runs");
  outcome.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json m;
  m["kind"] = "sweep";
  m["version"] = version();
  m["git_commit"] = git_commit();
  m["grid"] = plan.grid;
  m["grid_digest"] = plan.digest;
  m["columns"] = plan.columns;
  m["seeds"] = plan.seeds;
  m["shard_index"] = o.shard_index;
  m["shard_count"] = o.shard_count;
  m["runs_total"] = plan.runs.size();
  m["runs_in_shard"] = mine.size();
  m["tables"] = {"runs", "timing"};
  m["headers"] = {{"runs", SweepRunsHeader(plan)}, {"timing", SweepTimingHeader()}};
  m["rows"] = {{"runs", mine.size()}, {"timing", mine.size()}};
  m["runs_with_rows"] = mine.size();
  m["runs_failed"] = outcome.failed;
  m["resumed"] = outcome.resumed;
  m["resume_rejected"] = outcome.rejected;
  m["isolate"] = o.isolate;
  m["wall_s"] = outcome.wall_s;
  WriteFileAtomic(o.staging + "/manifest.json", m.dump(2) + "\n");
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
    if (static_cast<int>(r.id % shard_count) != shard_index) continue;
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
