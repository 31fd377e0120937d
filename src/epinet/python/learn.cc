// epinet.learn and LearnResult.
//
// learn runs RunLearn (jobs/learn_job.h) with the GIL released. A run of short iterations runs on
// the calling thread, which takes the GIL between iterations to check for signals (Ctrl-C raises
// KeyboardInterrupt once the iteration ends, a few tenths of a second at most). A longer run goes
// to a worker thread while the calling thread waits and checks for signals every kPollInterval:
// Ctrl-C raises at once, and the worker stops at its next iteration (its result is dropped). A
// callback, when given, is called on the calling thread after each iteration with that
// iteration's record; a false return stops the run (status "stopped").
//
// A LearnResult persists as the four files of `epinet learn --out`: pickling carries them, load()
// reads them, and both rebuild the problem from config.json (same seed → same b; checked against
// problem.json) and the task episode from W, so every attribute is as after the run.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "epinet/backends/factory.h"
#include "epinet/core/error.h"
#include "epinet/core/io.h"
#include "epinet/core/math.h"
#include "epinet/core/output_set.h"
#include "epinet/known_model/lqr.h"
#include "epinet/python/bindings.h"
#include "epinet/python/common.h"
#include "epinet/setup/config_keys.h"

namespace epinet::python {
namespace {

namespace fs = std::filesystem;
using namespace pybind11::literals;
using nlohmann::json;

constexpr auto kPollInterval = std::chrono::milliseconds(20);

// ---- the attributes -------------------------------------------------------------------------------

py::dict Iterations(const LearnReport& r) {
  const auto& h = r.learn.history;
  const auto& m = r.metrics;
  const size_t N = h.size();
  py::array_t<long long> k(N), samples(N), rank(N);
  py::array_t<bool> lesioned(N);
  py::array_t<double> gamma(N), W_rel_err(N), dH_rel(N), H_eval_err(N), J_ratio(N), cost(N), cond(N), secs(N);
  for (size_t i = 0; i < N; ++i) {
    k.mutable_at(i) = h[i].k;
    gamma.mutable_at(i) = h[i].gamma;
    samples.mutable_at(i) = h[i].samples;
    W_rel_err.mutable_at(i) = m[i].W_rel_err;
    dH_rel.mutable_at(i) = h[i].dH_rel;
    H_eval_err.mutable_at(i) = m[i].H_eval_err;
    J_ratio.mutable_at(i) = m[i].J_ratio;
    cost.mutable_at(i) = h[i].episode_cost;
    lesioned.mutable_at(i) = h[i].lesioned;
    rank.mutable_at(i) = h[i].rank;
    cond.mutable_at(i) = h[i].cond_estimate;
    secs.mutable_at(i) = h[i].seconds;
  }
  // The columns of iterations.csv, in its order.
  py::dict d;
  d["k"] = k;
  d["gamma"] = gamma;
  d["samples"] = samples;
  d["W_rel_err"] = W_rel_err;
  d["dH_rel"] = dH_rel;
  d["H_eval_err"] = H_eval_err;
  d["J_ratio"] = J_ratio;
  d["episode_cost"] = cost;
  d["lesioned"] = lesioned;
  d["rank"] = rank;
  d["cond_estimate"] = cond;
  d["seconds"] = secs;
  py::list solver;  // the solver each iteration's regression used (auto: csne or its qr fallback)
  for (size_t i = 0; i < N; ++i) solver.append(ToString(h[i].solver_used));
  d["solver"] = py::module_::import("numpy").attr("array")(solver, "dtype"_a = "U");
  if (r.problem.plant().reports_limits()) {  // limit activity per iteration
    const auto& lim = r.limits_per_iteration;
    py::array_t<long long> clamped(N), joint_limit(N);
    for (size_t i = 0; i < N; ++i) {
      clamped.mutable_at(i) = i < lim.size() ? lim[i].ctrl_clamped : 0;
      joint_limit.mutable_at(i) = i < lim.size() ? lim[i].joint_limit : 0;
    }
    d["ctrl_clamped"] = clamped;
    d["joint_limit"] = joint_limit;
  }
  return d;
}

py::dict Task(const LearnReport& r) {
  const TaskOutcome& t = r.task;
  py::dict d;
  d["success"] = t.success;
  d["final_error"] = t.final_error;
  d["max_abs_theta_deg"] = t.max_abs_theta_deg;
  d["cost"] = t.cost;
  d["diverged"] = t.diverged;
  // Ω_0 … Ω_T of the noise-free task episode on the learner's plant, one row per step.
  Eigen::MatrixXd traj(t.trajectory.size(), t.trajectory.empty() ? 0 : t.trajectory[0].size());
  for (size_t i = 0; i < t.trajectory.size(); ++i) traj.row(i) = t.trajectory[i].transpose();
  d["trajectory"] = traj;
  return d;
}

const std::string& FileText(const OutputFiles& files, const std::string& name) {
  for (const auto& [n, text] : files)
    if (n == name) return text;
  throw ConfigError("no " + name);
}

// result.json's content (matrices as NumPy arrays; its episode count as `iterations_run`), with
// the W* of the intact plant and the lesion fields always present, the task's generic fields and
// trajectory merged into `task`, and the resolved config, the problem and the per-iteration
// columns.
py::dict ToDict(const PyLearnResult& res) {
  const LearnReport& p = res.r();
  py::dict d = FromJson(res.files ? json::parse(FileText(*res.files, "result.json")) : LearnResultJson(p), true);
  d["iterations_run"] = d["iterations"];
  d["W_star_intact"] = p.W_star_intact;
  d["lesion_units"] = p.final_lesion;
  d["lesion_episode"] = p.learn.lesion_episode;
  py::dict task = Task(p);
  for (auto item : py::dict(d["task"])) task[item.first] = item.second;
  d["task"] = task;
  d["config"] = FromJson(SettingsToJson(p.problem.settings), true);
  d["problem"] = ProblemDict(p.problem);
  d["iterations"] = Iterations(p);
  return d;
}

std::string Repr(const PyLearnResult& res) {
  const LearnReport& p = res.r();
  const Settings& s = p.problem.settings;
  char err[32];
  std::snprintf(err, sizeof err, "%.3e", p.W_rel_err);
  return "<epinet.LearnResult " + s.plant + "/" + ToString(s.backend) + " n=" + std::to_string(s.n) + " seed=" +
         std::to_string(s.seed) + ": " + ToString(p.learn.status) + " after " + std::to_string(p.learn.iterations) +
         " episodes, W_rel_err " + err + ", task " + (p.task.success ? "ok" : "FAILED") + ">";
}

// ---- rebuilding a result from its files -----------------------------------------------------------

LearnStatus ParseStatus(const std::string& name, const std::string& where) {
  for (LearnStatus s : {LearnStatus::kConverged, LearnStatus::kMaxIter, LearnStatus::kDiverged,
                        LearnStatus::kRankDeficient, LearnStatus::kFell, LearnStatus::kStopped})
    if (name == ToString(s)) return s;
  throw ConfigError(where + ": unknown status \"" + name + "\"");
}

// A number of result.json; null is how JSON writes an infinite error or cost (a non-finite W).
double Number(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw ConfigError(where + ": result.json has no \"" + key + "\"");
  const json& v = j[key];
  if (v.is_null()) return std::numeric_limits<double>::infinity();
  if (!v.is_number()) throw ConfigError(where + ": result.json's \"" + key + "\" is not a number");
  return v.get<double>();
}

Eigen::MatrixXd Matrix(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_array()) throw ConfigError(where + ": no matrix \"" + key + "\"");
  const json& a = j[key];
  const size_t rows = a.size(), cols = rows ? a[0].size() : 0;
  Eigen::MatrixXd M(rows, cols);
  for (size_t r = 0; r < rows; ++r) {
    if (!a[r].is_array() || a[r].size() != cols) throw ConfigError(where + ": \"" + key + "\" is not a matrix");
    for (size_t c = 0; c < cols; ++c) {
      const json& x = a[r][c];
      if (!x.is_null() && !x.is_number()) throw ConfigError(where + ": \"" + key + "\" is not a matrix of numbers");
      M(r, c) = x.is_null() ? std::numeric_limits<double>::quiet_NaN() : x.get<double>();
    }
  }
  return M;
}

json ParseJson(const OutputFiles& files, const std::string& name, const std::string& where) {
  try {
    return json::parse(FileText(files, name));
  } catch (const json::exception& e) {
    throw ConfigError(where + ": " + name + " is not valid JSON (" + e.what() + ")");
  }
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

// iterations.csv back into the per-iteration records, metrics and limit counts.
void ReadIterations(const std::string& text, LearnReport& rep, const std::string& where) {
  std::stringstream ss(text);
  std::string line;
  std::getline(ss, line);
  const std::vector<std::string> header = SplitCsv(line);
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  for (const char* c : {"k", "gamma", "samples", "W_rel_err", "dH_rel", "H_eval_err", "J_ratio", "episode_cost",
                        "lesioned", "rank", "cond_estimate", "seconds", "solver"})
    if (!col.count(c)) throw ConfigError(where + ": iterations.csv has no column " + c);
  const bool limits = col.count("ctrl_clamped") && col.count("joint_limit");
  while (std::getline(ss, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCsv(line);
    if (cells.size() != header.size()) throw ConfigError(where + ": iterations.csv has a row of another width");
    auto num = [&](const char* c) {
      const std::string& s = cells[col[c]];
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      if (end == s.c_str() || *end) throw ConfigError(where + ": iterations.csv: " + c + " \"" + s + "\" is not a number");
      return v;
    };
    IterationRecord rec;
    rec.k = static_cast<int>(num("k"));
    rec.gamma = num("gamma");
    rec.samples = static_cast<int>(num("samples"));
    rec.dH_rel = num("dH_rel");
    rec.episode_cost = num("episode_cost");
    rec.lesioned = num("lesioned") != 0;
    rec.rank = static_cast<int>(num("rank"));
    rec.cond_estimate = num("cond_estimate");
    rec.seconds = num("seconds");
    try {
      rec.solver_used = ParseLstsqSolver(cells[col["solver"]]);
    } catch (const std::exception&) {
      throw ConfigError(where + ": iterations.csv: unknown solver \"" + cells[col["solver"]] + "\"");
    }
    IterationMetrics m;
    m.W_rel_err = num("W_rel_err");
    m.H_eval_err = num("H_eval_err");
    m.J_ratio = num("J_ratio");
    rep.learn.history.push_back(std::move(rec));
    rep.metrics.push_back(m);
    if (limits) rep.limits_per_iteration.push_back({static_cast<long>(num("ctrl_clamped")), static_cast<long>(num("joint_limit"))});
  }
}

constexpr const char* kOutputNames[] = {"config.json", "problem.json", "iterations.csv", "result.json"};

// The report of the run these files record. `where` names them in errors.
std::shared_ptr<LearnReport> ReportFromFiles(const OutputFiles& files, const std::string& where) {
  for (const char* name : kOutputNames) {
    bool found = false;
    for (const auto& f : files) found = found || f.first == name;
    if (!found) throw ConfigError(where + ": no " + name + " (not the output of `epinet learn`)");
  }
  const json cfg = ParseJson(files, "config.json", where), prob = ParseJson(files, "problem.json", where),
             res = ParseJson(files, "result.json", where);
  auto rep = std::make_shared<LearnReport>();
  const Settings s = ResolveSettingsJson(cfg);
  const std::unique_ptr<PlantBackend> backend = MakeBackend(s);
  Rng rng(s.seed);
  rep->problem = BuildProblem(s, rng);
  backend->Prepare(rep->problem);
  const Problem& pr = rep->problem;
  const Eigen::MatrixXd b = Matrix(prob, "b", where);
  if (b.rows() != pr.b.rows() || b.cols() != pr.b.cols() || !(b.array() == pr.b.array()).all())
    throw ConfigError(where + ": config.json does not give problem.json's readout b (another epinet version or model?)");

  LearnResult& L = rep->learn;
  if (!res.contains("status") || !res["status"].is_string() || !res.contains("iterations"))
    throw ConfigError(where + ": result.json has no status");
  L.status = ParseStatus(res["status"].get<std::string>(), where);
  L.message = res.value("message", "");
  L.iterations = res["iterations"].get<int>();
  L.W = Matrix(res, "W", where);
  if (L.W.rows() != pr.n || L.W.cols() != 2 * pr.m + pr.n)
    throw ConfigError(where + ": result.json's W does not have the shape of the problem");
  L.lesion_episode = res.value("lesion_episode", -1);
  L.wall_s = Number(res, "learn_s", where);
  rep->W_star = Matrix(res, "W_star", where);
  rep->W_star_paper = Matrix(res, "W_star_paper", where);
  rep->W_star_intact = res.contains("W_star_intact") ? Matrix(res, "W_star_intact", where) : rep->W_star;
  rep->W_rel_err = Number(res, "W_rel_err", where);
  rep->W_rel_err_paper = Number(res, "W_rel_err_paper", where);
  rep->J = Number(res, "J", where);
  rep->J_star = Number(res, "J_star", where);
  rep->J_ratio = Number(res, "J_ratio", where);
  rep->rho_closed_loop = Number(res, "rho_closed_loop", where);
  rep->wall_s = Number(res, "wall_s", where);
  if (s.lesion && L.lesion_episode >= 0) rep->final_lesion = s.lesion->units;
  if (res.contains("limits")) {
    const json& lim = res["limits"];
    rep->limits = {lim.value("ctrl_clamped_steps", 0L), lim.value("joint_limit_steps", 0L)};
    const json acts = lim.value("clamped_actuators", json::object()), joints = lim.value("limited_joints", json::object());
    for (const auto& [name, c] : acts.items()) rep->clamped_actuators.emplace_back(name, c.get<long>());
    for (const auto& [name, c] : joints.items()) rep->limited_joints.emplace_back(name, c.get<long>());
  }
  ReadIterations(FileText(files, "iterations.csv"), *rep, where);
  // The task episode (its trajectory is in no file) on the plant as the run left it.
  const std::unique_ptr<Plant> plant = backend->MakePlant(pr);
  plant->SetLesion(rep->final_lesion);
  rep->task = RunTaskCheck(pr, *plant, L.W);
  return rep;
}

PyLearnResult FromFiles(OutputFiles files, const std::string& where) {
  PyLearnResult out;
  {
    py::gil_scoped_release release;
    out.rep = ReportFromFiles(files, where);
  }
  out.files = std::make_shared<const OutputFiles>(std::move(files));
  EmitWarnings();
  return out;
}

PyLearnResult Load(const std::string& path) {
  fs::path dir(path);
  std::error_code ec;
  if (fs::is_regular_file(dir, ec) && dir.filename() == "result.json") dir = dir.has_parent_path() ? dir.parent_path() : ".";
  if (!fs::is_directory(dir, ec)) throw ConfigError("load(): " + path + " is not a directory");
  OutputFiles files;
  for (const char* name : kOutputNames) {
    const fs::path f = dir / name;
    std::ifstream in(f, std::ios::binary);
    if (!in) throw ConfigError("load(): " + path + " has no " + name + " (not the output of `epinet learn`)");
    std::ostringstream text;
    text << in.rdbuf();
    files.emplace_back(name, text.str());
  }
  return FromFiles(std::move(files), path);
}

void Save(const PyLearnResult& res, const std::string& dir) {
  py::gil_scoped_release release;
  // The command line's rules (core/output_set.h): a learn output set is replaced whole, any other
  // non-empty directory is refused.
  OutputSet set(dir, "save(): dir", ReplacingSet("result.json"));
  res.WriteTo(set.staging());
  set.Commit();
}

// ---- learning on a worker thread ------------------------------------------------------------------

// What the calling thread and the worker share. The worker never touches Python objects.
struct LearnJob {
  Settings s;
  bool has_callback = false;
  LearnReport rep;
  std::exception_ptr error;
  std::mutex mu;
  std::condition_variable cv;
  bool done = false, cancel = false;
  // One iteration handed to the callback: the worker waits until `pending` is cleared.
  bool pending = false, verdict = true;
  IterationRecord rec;
  double W_rel_err = 0.0;
  std::map<bool, Eigen::MatrixXd> W_star;  // per lesion state, computed once
};

// ‖W_{k+1} − W*‖_F / ‖W*‖_F of a record, W* of the reference map as lesioned in that iteration
// (computed once per lesion state into `cache`), as iterations.csv's W_rel_err; NaN without W_{k+1}.
double IterationError(const Problem& pr, const IterationRecord& r, std::map<bool, Eigen::MatrixXd>& cache) {
  if (!r.W_next.size()) return std::numeric_limits<double>::quiet_NaN();
  auto it = cache.find(r.lesioned);
  if (it == cache.end()) {
    const std::vector<int> units = r.lesioned && pr.settings.lesion ? pr.settings.lesion->units : std::vector<int>{};
    const AugmentedSystem ref = pr.ReferenceSystem(units);
    it = cache.emplace(r.lesioned, DiscountedDare(ref.A, ref.B, pr.cost.Q, pr.cost.R, pr.settings.gamma).W).first;
  }
  return RelErr(r.W_next, it->second);
}

std::mutex g_detached_mutex;
std::vector<std::shared_ptr<LearnJob>> g_detached;  // interrupted runs still finishing

void Work(const std::shared_ptr<LearnJob>& job) {
  try {
    const std::unique_ptr<PlantBackend> backend = MakeBackend(job->s);  // loads and checks a MuJoCo model
    LearnJob* j = job.get();
    const LearnObserver observer = [j](const Problem& pr, const IterationRecord& r) {
      {
        std::lock_guard<std::mutex> lock(j->mu);
        if (j->cancel) return false;
        if (!j->has_callback) return true;
      }
      const double err = IterationError(pr, r, j->W_star);
      std::unique_lock<std::mutex> lock(j->mu);
      j->rec = r;
      j->W_rel_err = err;
      j->pending = true;
      j->cv.notify_all();
      j->cv.wait(lock, [j] { return !j->pending || j->cancel; });
      return j->verdict && !j->cancel;
    };
    job->rep = RunLearn(job->s, *backend, observer);
  } catch (...) {
    job->error = std::current_exception();
  }
  {
    std::lock_guard<std::mutex> lock(job->mu);
    job->done = true;
  }
  job->cv.notify_all();
}

py::dict CallbackInfo(const IterationRecord& r, double W_rel_err) {
  py::dict d;
  d["k"] = r.k;
  d["W"] = r.W_next.size() ? r.W_next : r.W;
  d["W_k"] = r.W;
  d["H"] = r.H;
  d["dH_rel"] = r.dH_rel;
  d["W_rel_err"] = W_rel_err;
  d["episode_cost"] = r.episode_cost;
  d["samples"] = r.samples;
  d["gamma"] = r.gamma;
  d["lesioned"] = r.lesioned;
  d["seconds"] = r.seconds;
  return d;
}

void Cancel(LearnJob& job) {
  {
    std::lock_guard<std::mutex> lock(job.mu);
    job.cancel = true;
  }
  job.cv.notify_all();
}

// Runs whose iterations are short (T p² below kInlineWork: a few tenths of a second at most) learn
// on the calling thread: the observer takes the GIL between iterations to check for signals and
// call the callback. That saves the two thread hand-offs, which cost milliseconds on a loaded
// machine; a longer run takes the worker thread, where Ctrl-C does not wait for an iteration.
constexpr double kInlineWork = 5e8;

LearnReport LearnInline(const Settings& s, const py::object& callback) {
  std::optional<py::error_already_set> error;  // a signal's or the callback's exception
  std::map<bool, Eigen::MatrixXd> W_star;
  LearnReport rep;
  {
    py::gil_scoped_release release;
    const std::unique_ptr<PlantBackend> backend = MakeBackend(s);
    const LearnObserver observer = [&](const Problem& pr, const IterationRecord& r) {
      const double err = callback.is_none() ? 0.0 : IterationError(pr, r, W_star);
      py::gil_scoped_acquire acquire;
      try {
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        if (callback.is_none()) return true;
        const py::object out = callback(CallbackInfo(r, err));
        return out.is_none() || static_cast<bool>(py::bool_(out));
      } catch (py::error_already_set& e) {
        error.emplace(std::move(e));
        return false;  // the run ends "stopped"; the exception is raised once it has
      }
    };
    rep = RunLearn(s, *backend, observer);
  }
  if (error) throw std::move(*error);
  return rep;
}

// The result of a finished run, with its warnings emitted (the run's own: joints left out).
PyLearnResult Finished(LearnReport rep) {
  const json& info = rep.problem.backend_info;
  if (info.is_object() && info.contains("unmapped_joints") && !info["unmapped_joints"].empty()) {
    std::string names;
    for (const auto& n : info["unmapped_joints"]) names += (names.empty() ? "" : ", ") + n.get<std::string>();
    HoldWarning("joints not in the state (simulated, not observed): " + names);
  }
  EmitWarnings();
  return PyLearnResult{std::make_shared<LearnReport>(std::move(rep)), nullptr};
}

PyLearnResult Learn(const Settings& s, const py::object& callback) {
  if (static_cast<double>(s.T) * s.feature_count() * s.feature_count() <= kInlineWork) {
    LearnReport rep;
    try {
      rep = LearnInline(s, callback);
    } catch (...) {
      EmitWarnings();
      throw;
    }
    return Finished(std::move(rep));
  }
  auto job = std::make_shared<LearnJob>();
  job->s = s;
  job->has_callback = !callback.is_none();
  std::thread worker([job] { Work(job); });
  for (;;) {
    bool pending = false;
    {
      py::gil_scoped_release release;
      std::unique_lock<std::mutex> lock(job->mu);
      job->cv.wait_for(lock, kPollInterval, [&] { return job->done || job->pending; });
      if (job->done) break;
      pending = job->pending;
    }
    if (PyErr_CheckSignals() != 0) {  // KeyboardInterrupt (or another signal handler's exception)
      Cancel(*job);
      {
        std::lock_guard<std::mutex> lock(g_detached_mutex);
        g_detached.push_back(job);
      }
      worker.detach();  // it stops at its next iteration; the interpreter waits for it at exit
      throw py::error_already_set();
    }
    if (!pending) continue;
    bool verdict = true;
    try {
      const py::object out = callback(CallbackInfo(job->rec, job->W_rel_err));
      verdict = out.is_none() || py::bool_(out);
    } catch (...) {
      Cancel(*job);
      {
        py::gil_scoped_release release;
        worker.join();
      }
      throw;
    }
    {
      std::lock_guard<std::mutex> lock(job->mu);
      job->verdict = verdict;
      job->pending = false;
    }
    job->cv.notify_all();
  }
  {
    py::gil_scoped_release release;
    worker.join();
  }
  EmitWarnings();
  if (job->error) std::rethrow_exception(job->error);
  return Finished(std::move(job->rep));
}

// At interpreter exit: interrupted runs are told to stop and waited for (a thread still running
// while the process tears down its statics could crash it).
void WaitForDetached() {
  std::vector<std::shared_ptr<LearnJob>> jobs;
  {
    std::lock_guard<std::mutex> lock(g_detached_mutex);
    jobs.swap(g_detached);
  }
  py::gil_scoped_release release;
  for (const auto& job : jobs) {
    Cancel(*job);
    std::unique_lock<std::mutex> lock(job->mu);
    job->cv.wait(lock, [&] { return job->done; });
  }
}

std::vector<std::string> LearnNames() {
  std::vector<std::string> v = RunArgNames();
  v.push_back("callback");
  return v;
}

}  // namespace

void PyLearnResult::WriteTo(const std::string& dir) const {
  EnsureDirectory(dir);
  for (const auto& [name, text] : Files()) WriteFileAtomic(dir + "/" + name, text);
}

void RegisterLearn(py::module_& m) {
  py::class_<PyLearnResult>(m, "LearnResult",
                            "The outcome of epinet.learn (or epinet.load of an `epinet learn` output): the learned\n"
                            "policy, the known-model optimum it is compared with, the problem and one record per\n"
                            "iteration. Picklable (as the files of `epinet learn --out`); copy.deepcopy works.")
      .def_property_readonly("status", [](const PyLearnResult& r) { return ToString(r.r().learn.status); },
                             "how the run ended: 'converged', 'max_iter', 'diverged', 'rank_deficient', 'fell'\n"
                             "or 'stopped' (the callback returned False); a run that did not converge is a\n"
                             "result, not an exception")
      .def_property_readonly("converged", [](const PyLearnResult& r) { return r.r().learn.status == LearnStatus::kConverged; },
                             "status == 'converged'")
      .def_property_readonly("message", [](const PyLearnResult& r) { return r.r().learn.message; })
      .def_property_readonly("iterations_run", [](const PyLearnResult& r) { return r.r().learn.iterations; },
                             "episodes run")
      .def_property_readonly(
          "W", [](const PyLearnResult& r) -> const Eigen::MatrixXd& { return r.r().learn.W; },
          py::return_value_policy::reference_internal, "learned policy W, ndarray (n, n'), read-only view")
      .def_property_readonly(
          "W_star", [](const PyLearnResult& r) -> const Eigen::MatrixXd& { return r.r().W_star; },
          py::return_value_policy::reference_internal, "optimum W* of the reference map (lesioned as at the end), (n, n')")
      .def_property_readonly(
          "W_star_paper", [](const PyLearnResult& r) -> const Eigen::MatrixXd& { return r.r().W_star_paper; },
          py::return_value_policy::reference_internal, "optimum of the paper's Euler model, (n, n')")
      .def_property_readonly("W_rel_err", [](const PyLearnResult& r) { return r.r().W_rel_err; },
                             "|W - W*|_F / |W*|_F")
      .def_property_readonly("J_ratio", [](const PyLearnResult& r) { return r.r().J_ratio; }, "J(W) / J*")
      .def_property_readonly("task_success", [](const PyLearnResult& r) { return r.r().task.success; },
                             "the plant's task check of W passed")
      .def_property_readonly("task", [](const PyLearnResult& r) { return Task(r.r()); },
                             "the task check: success, final_error, cost, diverged and its noise-free\n"
                             "trajectory (T+1, n') on the learner's plant")
      .def_property_readonly("problem", [](const PyLearnResult& r) { return ProblemDict(r.r().problem); },
                             "the problem.json of the run: A, B (augmented paper model), Q, R, W0, b,\n"
                             "A_reference, B_reference (the map W* is computed for), … as ndarrays")
      .def_property_readonly("config",
                             [](const PyLearnResult& r) { return FromJson(SettingsToJson(r.r().problem.settings)); },
                             "the resolved settings (config.json of the run)")
      .def_property_readonly("iterations", [](const PyLearnResult& r) { return Iterations(r.r()); },
                             "one 1-D ndarray per column of iterations.csv (k, gamma, samples, W_rel_err, …)")
      .def_property_readonly("wall_s", [](const PyLearnResult& r) { return r.r().wall_s; },
                             "seconds of the C++ run (problem, learning, metrics, task check)")
      .def("to_dict", &ToDict,
           "result.json's content as a plain dict of ndarrays and numbers (its episode count as\n"
           "`iterations_run`), with `config`, `problem` and the per-iteration columns as `iterations`.")
      .def(
          "save",
          [](const PyLearnResult& r, py::args args, py::kwargs kwargs) {
            const Args a("save", args, kwargs, {"dir"});
            if (!a.Has("dir")) throw py::type_error("save() needs dir");
            Save(r, *a.Path("dir"));
          },
          "save(dir): write config.json, problem.json, iterations.csv and result.json into DIR, the files\n"
          "of `epinet learn --out DIR` (the same writer; a loaded result writes the files it came from).\n"
          "As the command line: an earlier learn output in DIR is replaced whole, any other non-empty\n"
          "directory is refused (ConfigError). dir: str or os.PathLike, relative to the working directory.")
      .def("__repr__", &Repr)
      .def(py::pickle(
          [](const PyLearnResult& r) {
            py::dict files;
            for (const auto& [name, text] : r.Files()) files[py::str(name)] = py::bytes(text);
            return py::make_tuple(1, files);
          },
          [](const py::tuple& t) {
            if (t.size() != 2 || t[0].cast<int>() != 1) throw py::value_error("not a pickled epinet.LearnResult");
            OutputFiles files;
            for (auto item : t[1].cast<py::dict>()) files.emplace_back(item.first.cast<std::string>(), item.second.cast<std::string>());
            return FromFiles(std::move(files), "pickled LearnResult");
          }));

  m.def(
      "learn",
      [](py::args args, py::kwargs kwargs) {
        const Args a("learn", args, kwargs, LearnNames(), {}, true);
        const py::object callback = a.Get("callback");
        if (!callback.is_none() && !PyCallable_Check(callback.ptr()))
          throw py::type_error("learn(): callback must be callable, got " + py::repr(callback).cast<std::string>());
        return Learn(ResolveArgs(RunArgsOf(a)), callback);
      },
      R"doc(learn(plant=None, backend=None, config=None, seed=None, model=None, joints=None, actuators=None, callback=None, **keys)

Learn W with Algorithm 1 and compare it with the known-model optimum W*, as `epinet learn`.

plant      "pointmass" | "cartpole" | "mjcf" (any plant kind the command line accepts)
backend    "linear" (the paper's Euler model) | "mujoco"
config     dict with the keys of a JSON config (n, dt, gamma, T, sigma2, tol, max_iter, W0,
           lesion, solver, theta0_max, strategy, ...), or the path of a JSON config file
seed       random seed (b, exploration noise, initial states)
model      MJCF file (str or os.PathLike, relative to the working directory) or a shipped model
           by name ("cartpole"); model without plant is the generic MJCF plant, as --model
joints, actuators   MuJoCo backend: the mapping (lists of names)
callback   called after each iteration with a dict: k, W (W_{k+1}, ndarray (n, n')), W_k, H,
           dH_rel, W_rel_err (against W* of the reference map), episode_cost, samples, gamma,
           lesioned, seconds. Returning False stops the run (status "stopped").
**keys     any further config key, e.g. n=10, T=400, lesion={"units": [2], "at": "converged"}
The keyword arguments override the config's keys, as the command line's flags override --config.

Returns a LearnResult whatever the outcome (branch on .status / .task_success). Raises
epinet.ConfigError (a ValueError) with the command line's message for bad input. Ctrl-C raises
KeyboardInterrupt within a fraction of a second (the C++ work runs with the GIL released);
epinet's warnings arrive as Python warnings (epinet.EpinetWarning).)doc");

  m.def(
      "load",
      [](py::args args, py::kwargs kwargs) {
        const Args a("load", args, kwargs, {"dir"});
        if (!a.Has("dir")) throw py::type_error("load() needs dir");
        return Load(*a.Path("dir"));
      },
      R"doc(load(dir) -> LearnResult

The result of an `epinet learn --out DIR` run (or of LearnResult.save): DIR or its result.json.
The problem is rebuilt from config.json (checked against problem.json's b) and the task episode
from W, so every attribute is as after the run; save() writes the same files back.
Raises epinet.ConfigError when DIR is not such an output.)doc");

  py::module_::import("atexit").attr("register")(py::cpp_function(&WaitForDetached));
}

}  // namespace epinet::python
