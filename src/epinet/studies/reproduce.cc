#include "epinet/studies/reproduce.h"

#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <set>

#include "epinet/learning/least_squares.h"
#include "epinet/learning/quadratic_features.h"
#include "epinet/backends/factory.h"
#include "epinet/studies/beyond_paper.h"
#include "epinet/studies/runner.h"
#include "epinet/setup/settings.h"
#include "epinet/core/format.h"
#include "epinet/core/io.h"
#include "epinet/core/journal.h"
#include "epinet/core/strict.h"
#include "epinet/core/paths.h"
#include "epinet/core/progress.h"
#include "epinet/core/version.h"
#include "epinet/core/subprocess.h"
#include "epinet/core/math.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/known_model/lqr.h"
#include "epinet/backends/mujoco_backend.h"
#include "epinet/jobs/gap_job.h"
#include "epinet/jobs/roa_job.h"
#include "epinet/mujoco/model.h"
#include "epinet/plants/problem.h"

namespace epinet {
namespace {


std::string Join(const std::vector<std::string>& v, char sep = ',') {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? std::string(1, sep) : "") + v[i];
  return s;
}
std::string Num(double v) { return CsvNumber(v); }
std::string Int(long long v) { return std::to_string(v); }
std::string Bool(bool b) { return b ? "1" : "0"; }

// The paper's settings for a plant on a backend; experiments change keys of this Config and
// resolve it once.
Config Base(const PlantSpec* plant, BackendKind backend, std::uint64_t seed) {
  Config c;
  c.values.plant = plant->name();
  c.values.backend = backend;
  c.Set("seed", seed);
  return c;
}

// A learner run on the settings' backend, with the backend kept for further plants.
struct BackendRun {
  std::unique_ptr<PlantBackend> backend;
  LearnReport rep;
};
BackendRun Learn(const Settings& s) {
  BackendRun r;
  r.backend = MakeBackend(s);
  r.rep = RunLearn(s, *r.backend);
  return r;
}

// "plant,backend" of a CSV row.
std::string Key(const PlantSpec* plant, BackendKind backend) {
  return std::string(plant->name()) + "," + ToString(backend);
}

std::string UnitsString(const std::vector<int>& u) {
  std::vector<std::string> s;
  for (int x : u) s.push_back(Int(x));
  return Join(s, ';');
}

void TrajectoryRows(const Problem& pr, const TaskOutcome& task, const std::string& prefix,
                    std::vector<std::string>& rows, size_t max_steps = 1000000) {
  for (size_t t = 0; t < task.trajectory.size() && t < max_steps; ++t) {
    const auto [a, b] = pr.plant().PlotCoordinates(pr, task.trajectory[t]);
    rows.push_back(prefix + "," + Int(static_cast<long long>(t)) + "," + Num(t * pr.settings.dt) + "," + Num(a) +
                   "," + Num(b));
  }
}

// The nine elements of W shown in the paper's element plots: rows 0–2 × columns {0, 2, 2m}.
std::vector<std::pair<int, int>> NineElements(int m) {
  std::vector<std::pair<int, int>> e;
  for (int i = 0; i < 3; ++i)
    for (int j : {0, 2, 2 * m}) e.push_back({i, j});
  return e;
}

// ---- experiments -------------------------------------------------------------------------

TableRows Convergence(const PlantSpec* plant, BackendKind backend, std::uint64_t seed, bool detail) {
  const Settings s = Resolve(Base(plant, backend, seed));
  const BackendRun run = Learn(s);
  return ConvergenceTables(run.rep, *run.backend, detail);
}

TableRows EpisodeLength(const PlantSpec* plant, BackendKind backend, double ratio, std::uint64_t seed) {
  Config c = Base(plant, backend, seed);
  const int p = Resolve(c).feature_count();
  c.Set("T", std::max(1, static_cast<int>(std::lround(ratio * p))));
  c.Set("max_iter", 30);
  const Settings s = Resolve(c, {/*allow_underdetermined=*/true});
  const LearnReport rep = Learn(s).rep;
  TableRows t;
  t["episode_length"].push_back(Key(plant, backend) + "," + Int(s.n) + "," + Int(p) + "," + Int(s.T) + "," +
                                Num(static_cast<double>(s.T) / p) + "," + Int(static_cast<long long>(seed)) + "," +
                                ToString(rep.learn.status) + "," + Num(rep.W_rel_err) + "," +
                                Int(rep.learn.iterations));
  return t;
}

TableRows Threshold(const PlantSpec* plant, int n, int offset) {
  Config c = Base(plant, BackendKind::kLinear, 1);
  c.Set("n", n);
  const int p = FeatureCount(2 * 2 + 2 * n);  // n' + n = 2m + 2n, m = 2
  c.Set("T", p + offset);
  c.Set("max_iter", 40);
  const Settings s = Resolve(c, {/*allow_underdetermined=*/true});
  const LearnReport rep = Learn(s).rep;
  TableRows t;
  t["threshold"].push_back(std::string(plant->name()) + "," + Int(n) + "," + Int(p) + "," + Int(s.T) + "," + Int(offset) + "," +
                           ToString(rep.learn.status) + "," + Num(rep.W_rel_err));
  return t;
}

TableRows Discount(const PlantSpec* plant, BackendKind backend, double gamma) {
  Config c = Base(plant, backend, 1);
  c.Set("gamma", gamma);
  const Settings s = Resolve(c);
  const BackendRun run = Learn(s);
  const LearnReport& rep = run.rep;
  const Problem& pr = rep.problem;
  const AugmentedSystem sys = pr.ReferenceSystem();
  const DareResult opt = DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, gamma);
  auto plant_ptr = run.backend->MakePlant(pr);
  const TaskOutcome task = RunTaskCheck(pr, *plant_ptr, opt.W);
  TableRows t;
  const std::string pb = Key(plant, backend) + "," + Num(gamma);
  t["discount"].push_back(pb + "," + Bool(task.success) + "," + Num(task.final_error) + "," +
                          Num(SpectralRadius(sys.A + sys.B * opt.W)) + "," + ToString(rep.learn.status) + "," +
                          Num(rep.W_rel_err) + "," + Bool(rep.task.success));
  for (size_t k = 0; k < task.trajectory.size(); ++k) {
    const Eigen::VectorXd& Om = task.trajectory[k];
    const Eigen::VectorXd u = opt.W * Om;
    t["discount_cost"].push_back(pb + "," + Int(static_cast<long long>(k)) + "," +
                                 Num(Om.dot(pr.cost.Q * Om) + u.dot(pr.cost.R * u)));
  }
  return t;
}

TableRows Exploration(const PlantSpec* plant, BackendKind backend, double sigma2, std::uint64_t seed) {
  Config c = Base(plant, backend, seed);
  c.Set("sigma2", sigma2);
  const Settings s = Resolve(c);
  const LearnReport rep = Learn(s).rep;
  TableRows t;
  const std::string key = Key(plant, backend) + "," + Num(sigma2) + "," + Int(static_cast<long long>(seed));
  t["exploration"].push_back(key + "," + ToString(rep.learn.status) + "," + Num(rep.W_rel_err) + "," +
                             Int(rep.learn.iterations) + "," + Bool(rep.task.success));
  for (const auto& [i, j] : NineElements(2))
    t["exploration_w"].push_back(key + ",W" + Int(i) + "_" + Int(j) + "," + Num(rep.learn.W(i, j)) + "," +
                                 Num(rep.W_star(i, j)));
  return t;
}

TableRows LesionTimingRun(const PlantSpec* plant, BackendKind backend, LesionTiming timing) {
  Config c = Base(plant, backend, 1);
  const std::vector<int> units = RandomUnits(c.values.n, c.values.n / 2, 1);
  c.Set("lesion", LesionJson(LesionAt(timing, units)));
  const Settings s = Resolve(c);
  const BackendRun run = Learn(s);
  const LearnReport& rep = run.rep;
  const Problem& pr = rep.problem;
  const AugmentedSystem les = pr.ReferenceSystem(units);
  const Eigen::MatrixXd W_les = DiscountedDare(les.A, les.B, pr.cost.Q, pr.cost.R, s.gamma).W;
  TableRows t;
  const std::string key = Key(plant, backend) + "," + ToString(timing);
  for (const auto& r : rep.learn.history) {
    if (!r.W_next.size()) continue;
    t["lesion_timing"].push_back(key + "," + Int(r.k) + "," + Bool(r.lesioned) + "," +
                                 Num((r.W_next - rep.W_star_intact).norm() / rep.W_star_intact.norm()) + "," +
                                 Num((r.W_next - W_les).norm() / W_les.norm()));
  }
  auto plant_ptr = run.backend->MakePlant(pr);
  const TaskOutcome intact = RunTaskCheck(pr, *plant_ptr, rep.W_star_intact);
  plant_ptr->SetLesion(units);
  const TaskOutcome before = RunTaskCheck(pr, *plant_ptr, rep.W_star_intact);
  const TaskOutcome after = RunTaskCheck(pr, *plant_ptr, rep.learn.W);
  TrajectoryRows(pr, intact, key + ",intact", t["lesion_trajectories"]);
  TrajectoryRows(pr, before, key + ",lesioned_not_relearned", t["lesion_trajectories"]);
  TrajectoryRows(pr, after, key + ",lesioned_relearned", t["lesion_trajectories"]);
  return t;
}

TableRows Robustness(const PlantSpec* plant, BackendKind backend, LesionTiming timing, int percent, std::uint64_t seed,
                     int subset, bool recover = false) {
  const Config c = Base(plant, backend, seed);
  const std::vector<int> units = LesionSubset(c.values.n, percent / 100.0, seed, subset);
  const LesionTrial trial = RunLesionTrial(c, units, timing, recover);
  TableRows t;
  t[recover ? "recovery" : "robustness"].push_back(Key(plant, backend) + "," + ToString(timing) + "," + Int(percent) +
                                                   "," + Int(static_cast<long long>(seed)) + "," + Int(subset) + "," +
                                                   UnitsString(units) + "," + ToString(trial.status) + "," +
                                                   Bool(trial.task_success) + "," + Bool(trial.dare_task_success) +
                                                   "," + Num(trial.W_rel_err));
  return t;
}

// Environment steps against accuracy for Algorithm 1 and for sample reuse (beyond the paper).
TableRows Samples(const PlantSpec* plant, BackendKind backend, Strategy strategy, std::uint64_t seed) {
  // At the paper's θ0 ≤ 10° the MuJoCo cart-pole is lost by both learners (see the gap study);
  // at θ0 ≤ 2° Algorithm 1 converges there, so the comparison is made at the plant's MuJoCo range.
  Config base = Base(plant, backend, seed);
  if (backend == BackendKind::kMujoco)
    if (const std::optional<double> range = plant->mujoco_training_theta0_max()) base.Set("theta0_max", *range);
  const AccuracyCurve c = SamplesToAccuracy(base, {strategy}, {seed}, 1e-8).front();
  TableRows t;
  for (size_t i = 0; i < c.samples.size(); ++i)
    t["samples"].push_back(Key(plant, backend) + "," + ToString(strategy) + "," + Int(static_cast<long long>(seed)) + "," +
                           Int(static_cast<long long>(i)) + "," + Int(c.samples[i]) + "," + Num(c.W_rel_err[i]));
  return t;
}

// A plant with an unstable open loop from W0 = 0 by discount annealing (beyond the paper).
TableRows AnnealFromZeroRun(const PlantSpec* plant, BackendKind backend, std::uint64_t seed) {
  Config c = Base(plant, backend, seed);
  c.Set("max_iter", backend == BackendKind::kLinear ? 200 : 80);
  const ZeroStartRun run = AnnealFromZero(c, {seed}).front();
  TableRows t;
  for (size_t k = 0; k < run.gamma.size(); ++k)
    t["anneal"].push_back(std::string(ToString(backend)) + "," + Int(static_cast<long long>(seed)) + "," +
                          Int(static_cast<long long>(k)) + "," + Num(run.gamma[k]) + "," +
                          Int(run.cumulative_samples[k]) + "," + Num(run.W_rel_err_k[k]) + "," +
                          ToString(run.status) + "," + Bool(run.task_success));
  return t;
}

// The nonlinear-vs-linearised gap study on MuJoCo (epinet gap) of a plant whose gap axis sweeps
// (the cart-pole): basins of attraction of four kinds of controllers on both plants, and the
// open-loop divergence table.
TableRows Gap(const PlantSpec* plant, bool quick) {
  const Config c = Base(plant, BackendKind::kMujoco, 1);
  const double dt = c.values.dt;
  GapSettings g;
  if (quick) {
    g.theta0_step_deg = 1.0;
    g.train_theta0_max_deg = {2.0};
  }
  const GapResult r = RunGapStudy(c, g);
  TableRows t;
  for (const GapRow& row : r.rows)
    t["gap"].push_back(row.controller + "," + row.plant + "," + Num(row.theta0_deg) + "," + Bool(row.success) + "," +
                       Num(row.max_abs_theta_deg) + "," + Num(row.cost));
  for (const OpenLoopRow& o : r.openloop)
    t["gap_openloop"].push_back(Num(o.theta0_deg) + "," + Num(o.mujoco_deg) + "," + Num(o.linearised_deg) + "," +
                                Num(o.euler_deg));
  for (const auto& [name, tr] : r.summary.at("training").items())
    t["gap_training"].push_back(name + "," + tr.value("backend", "") + "," + Num(tr.value("theta0_max", NAN)) + "," +
                                tr.value("status", "") + "," + Int(tr.value("iterations", 0)) + "," +
                                Num(tr.value("W_rel_err", NAN)) + "," + Num(tr.value("W_rel_err_paper", NAN)) + "," +
                                Bool(tr.value("task_success", false)));
  for (const GapTrajectory& tr : r.trajectories)
    for (size_t k = 0; k < tr.theta_deg.size(); ++k)
      t["gap_trajectories"].push_back(tr.controller + "," + tr.plant + "," + Num(tr.theta0_deg) + "," +
                                      Num(static_cast<double>(k) * dt) + "," + Num(tr.theta_deg[k]));
  return t;
}

// The region-of-attraction grid of the roa and curriculum experiments (the plant's default
// slice; a pool run, so one thread each).
RoaSettings RoaGrid(bool quick) {
  RoaSettings g;
  g.points = quick ? 11 : 41;
  g.samples = quick ? 300 : 2000;
  g.jobs = 1;
  return g;
}

void RoaRows(const RoaResult& r, TableRows& t, bool axes) {
  if (axes)
    for (const auto& [name, a] : {std::pair<const char*, const RoaAxis*>{"x", &r.x}, {"y", &r.y}})
      t["roa_axes"].push_back(std::string(name) + "," + a->name + "," + a->unit + "," + Num(a->lo) + "," +
                              Num(a->hi) + "," + Int(r.points));
  for (const RoaController& c : r.controllers) {
    for (const auto& [pname, pts] : {std::pair<const char*, const std::vector<RoaPoint>*>{"mujoco", &c.mujoco},
                                     {"linearised", &c.linearised}}) {
      for (const RoaPoint& p : *pts)
        t["roa"].push_back(c.name + "," + pname + "," + Int(p.ix) + "," + Int(p.iy) + "," + Num(p.x) + "," +
                           Num(p.y) + "," + p.outcome + "," + Num(p.time_to_return));
      const nlohmann::json& j = r.summary["controllers"][c.name]["plants"][pname];
      const nlohmann::json& b = j["basin_along_x_at_y0"];
      t["roa_summary"].push_back(c.name + "," + pname + "," + Num(j["returned_fraction"].get<double>()) + "," +
                                 Num(j["basin_area"].get<double>()) + "," + Num(b.is_null() ? NAN : b.get<double>()));
    }
  }
  for (const RoaCertificate& c : r.certificates)
    t["roa_certificates"].push_back(c.controller + "," + c.source + "," + Bool(c.available) + "," +
                                    Num(c.available ? c.level : NAN) + "," + Bool(c.at_sampled_bound) + "," +
                                    Num(c.available ? c.slice_fraction : NAN) + "," +
                                    Num(c.available ? c.basin_fraction : NAN) + "," + Int(c.inside_not_returned) +
                                    "," + Int(c.violations) + "," + Int(c.samples_full) + "," +
                                    Num(c.P_slice(0, 0)) + "," + Num(c.P_slice(0, 1)) + "," + Num(c.P_slice(1, 1)));
}

// The learned controller of the MuJoCo studies: learned on MuJoCo at the plant's first training
// range of the gap study (the cart-pole's 2°), from the plant's default W0 or from W0.
LearnReport LearnOnMujoco(const PlantSpec* plant, double theta0_max, const Eigen::MatrixXd* W0 = nullptr) {
  Config c = Base(plant, BackendKind::kMujoco, 1);
  c.Set("theta0_max", theta0_max);
  if (W0) c.Set("W0", MatrixToJson(*W0));
  const Settings s = Resolve(c);
  return Learn(s).rep;
}

// Regions of attraction on MuJoCo (epinet roa): W* of MuJoCo's linearisation, W* of the paper's
// model and W learned on MuJoCo, on the plant's default slice.
TableRows Roa(const PlantSpec* plant, bool quick) {
  const LearnReport learned = LearnOnMujoco(plant, plant->Gap().train_ranges.front());
  RoaSettings g = RoaGrid(quick);
  if (learned.learn.W.allFinite())
    g.given.push_back({Format("learned_mujoco_%gdeg", plant->Gap().train_ranges.front()), learned.learn.W,
                       FinalQFunction(learned.learn)});
  TableRows t;
  RoaRows(RunRoa(Base(plant, BackendKind::kMujoco, 1), g), t, true);
  return t;
}

// The curriculum (docs/roa.md): learn on MuJoCo from growing ranges of initial angles, each stage
// from the previous stage's W (model-free throughout), and map each stage's region of attraction.
TableRows Curriculum(const PlantSpec* plant, bool quick) {
  const std::vector<double> stages = quick ? std::vector<double>{2, 5, 10} : std::vector<double>{2, 5, 10, 15, 20};
  TableRows t;
  std::optional<Eigen::MatrixXd> W;
  for (size_t k = 0; k < stages.size(); ++k) {
    const LearnReport rep = LearnOnMujoco(plant, stages[k], W ? &*W : nullptr);
    long samples = 0;
    for (const IterationRecord& r : rep.learn.history) samples += r.samples;
    double basin = NAN, returned = NAN, certified = NAN;
    const bool usable = rep.learn.W.allFinite() && rep.learn.status == LearnStatus::kConverged;
    if (rep.learn.W.allFinite()) {
      RoaSettings g = RoaGrid(quick);
      g.stars = false;
      g.given.push_back({"stage", rep.learn.W, FinalQFunction(rep.learn)});
      const RoaResult r = RunRoa(Base(plant, BackendKind::kMujoco, 1), g);
      const nlohmann::json& j = r.summary["controllers"]["stage"]["plants"]["mujoco"];
      if (!j["basin_along_x_at_y0"].is_null()) basin = j["basin_along_x_at_y0"].get<double>();
      returned = j["returned_fraction"].get<double>();
      for (const RoaCertificate& c : r.certificates)
        if (c.source == "learned_H" && c.available) certified = c.slice_fraction;
    }
    t["curriculum"].push_back(Int(static_cast<long long>(k + 1)) + "," + Num(stages[k]) + "," +
                              ToString(rep.learn.status) + "," + Int(rep.learn.iterations) + "," + Int(samples) + "," +
                              Num(rep.W_rel_err) + "," + Num(basin) + "," + Num(returned) + "," + Num(certified) +
                              "," + Bool(rep.task.success));
    if (usable) W = rep.learn.W;  // the next stage starts from the last stage that learned
  }
  return t;
}

// The journal key of a run: its experiment and every parameter its result depends on
// ("robustness cartpole,mujoco before percent=50 seed=1 subset=0"). Keys must differ between
// runs (a test checks every plan); a seed is given as an integer.
std::string KeyPart(const std::string& s) { return s; }
std::string KeyPart(int seed) { return "seed=" + Int(seed); }
template <class... Parts>
std::string K(const std::string& experiment, const Parts&... parts) {
  std::string k = experiment;
  ((k += " " + KeyPart(parts)), ...);
  return k;
}

}  // namespace

nlohmann::json PaperDepartures(const Settings& run) {
  const Settings paper = Resolve(Base(&FindPlant(run.plant), BackendKind::kLinear, run.seed));
  const nlohmann::json a = SettingsToJson(run), b = SettingsToJson(paper);
  nlohmann::json out = nlohmann::json::object();
  for (const char* key : {"W0", "tol", "theta0_max", "solver", "T", "sigma2", "gamma", "dt", "strategy", "max_iter", "n"})
    if (a.contains(key) && (!b.contains(key) || a[key] != b[key])) out[key] = a[key];
  return out;
}

TableRows ConvergenceTables(const LearnReport& rep, const PlantBackend& backend, bool detail) {
  const Problem& pr = rep.problem;
  TableRows t;
  const std::string key = Key(&pr.plant(), pr.settings.backend) + "," + Int(static_cast<long long>(pr.settings.seed));
  for (size_t i = 0; i < rep.learn.history.size(); ++i) {
    const auto& r = rep.learn.history[i];
    const auto& m = rep.metrics[i];
    t["convergence"].push_back(key + "," + Int(r.k) + "," + Num(m.W_rel_err) + "," + Num(m.J_ratio - 1.0) + "," +
                               Num(m.H_eval_err) + "," + Num(r.dH_rel) + "," + ToString(rep.learn.status));
  }
  if (!detail) return t;
  const std::string pb = Key(&pr.plant(), pr.settings.backend);
  for (const auto& [name, M] : {std::pair<std::string, Eigen::MatrixXd>{"W_star", rep.W_star}, {"W_learned", rep.learn.W}})
    for (int i = 0; i < M.rows(); ++i)
      for (int j = 0; j < M.cols(); ++j)
        t["heatmap"].push_back(pb + "," + name + "," + Int(i) + "," + Int(j) + "," + Num(M(i, j)));
  const auto elems = NineElements(pr.m);
  for (const auto& r : rep.learn.history)
    for (const auto& [i, j] : elems)
      t["w_elements"].push_back(pb + "," + Int(r.k) + "," + "W" + Int(i) + "_" + Int(j) + "," + Num(r.W(i, j)) + "," +
                                Num(rep.W_star(i, j)));
  const int ns = 2 * pr.m;
  for (size_t k = 0; k < rep.task.trajectory.size() && k < 100; ++k)
    for (int u = 0; u < pr.n; ++u)
      t["activity"].push_back(pb + "," + Int(static_cast<long long>(k)) + "," + Int(u) + "," +
                              Num(rep.task.trajectory[k](ns + u)));
  auto plant_ptr = backend.MakePlant(pr);
  const TaskOutcome opt = RunTaskCheck(pr, *plant_ptr, rep.W_star);
  TrajectoryRows(pr, rep.task, pb + ",learned", t["trajectories"]);
  TrajectoryRows(pr, opt, pb + ",optimal", t["trajectories"]);
  return t;
}

const std::vector<std::string>& ExperimentNames() {
  static const std::vector<std::string> names = {"convergence", "episode_length", "threshold", "discount",
                                                 "exploration", "lesion_timing",  "robustness",
                                                 "gap",         "recovery",       "samples",
                                                 "anneal",      "roa",            "curriculum"};
  return names;
}

std::vector<ExperimentRun> PlanRuns(const ReproduceOptions& opt) {
  for (const auto& name : opt.only)
    if (std::find(ExperimentNames().begin(), ExperimentNames().end(), name) == ExperimentNames().end())
      throw ConfigError("unknown experiment \"" + name + "\" (known: " + Join(ExperimentNames(), ' ') + ")");
  auto selected = [&](const std::string& n) {
    return opt.only.empty() || std::find(opt.only.begin(), opt.only.end(), n) != opt.only.end();
  };
  const int seeds = opt.quick ? 2 : 5;
  const int subsets = opt.quick ? 1 : 4;
  const std::vector<const PlantSpec*> plants = PaperPlants();
  const std::vector<LesionTiming> timings = {LesionTiming::kBefore, LesionTiming::kAtK1, LesionTiming::kAfterConvergence};
  std::vector<ExperimentRun> runs;
  auto add = [&](const std::string& e, std::string key, std::function<TableRows()> f) {
    runs.push_back({e, std::move(key), std::move(f)});
  };
  // The gap study first: it is the longest single run, so the pool starts it early.
  if (selected("gap") && std::find(opt.backends.begin(), opt.backends.end(), BackendKind::kMujoco) != opt.backends.end())
    for (const PlantSpec* p : plants)
      if (p->Gap().sweep) add("gap", K("gap", "quick=" + Bool(opt.quick)), [p, q = opt.quick] { return Gap(p, q); });
  const bool on_mujoco = std::find(opt.backends.begin(), opt.backends.end(), BackendKind::kMujoco) != opt.backends.end();
  for (const PlantSpec* p : plants) {
    if (!on_mujoco || !p->Gap().sweep) continue;
    if (selected("roa")) add("roa", K("roa", "quick=" + Bool(opt.quick)), [p, q = opt.quick] { return Roa(p, q); });
    if (selected("curriculum"))
      add("curriculum", K("curriculum", "quick=" + Bool(opt.quick)), [p, q = opt.quick] { return Curriculum(p, q); });
  }
  for (const auto& b : opt.backends)
    for (const auto& p : plants) {
      if (selected("convergence"))
        for (int sd = 1; sd <= seeds; ++sd) add("convergence", K("convergence", Key(p, b), sd, "detail=" + Bool(sd == 1)), [=] { return Convergence(p, b, sd, sd == 1); });
      if (selected("episode_length"))
        for (double r : {0.5, 0.8, 0.9, 0.95, 0.99, 1.0, 1.01, 1.05, 1.1, 1.25, 1.5, 2.0, 3.0})
          for (int sd = 1; sd <= seeds; ++sd) add("episode_length", K("episode_length", Key(p, b), "ratio=" + Num(r), sd), [=] { return EpisodeLength(p, b, r, sd); });
      if (selected("discount"))
        for (double g : {0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 0.97, 0.99, 0.995, 0.999})
          add("discount", K("discount", Key(p, b), "gamma=" + Num(g)), [=] { return Discount(p, b, g); });
      if (selected("exploration"))
        for (double s2 : {1e-8, 1e-6, 1e-4, 1e-2, 1.0})
          for (int sd = 1; sd <= seeds; ++sd) add("exploration", K("exploration", Key(p, b), "sigma2=" + Num(s2), sd), [=] { return Exploration(p, b, s2, sd); });
      if (selected("lesion_timing"))
        for (LesionTiming tm : timings) add("lesion_timing", K("lesion_timing", Key(p, b), ToString(tm)), [=] { return LesionTimingRun(p, b, tm); });
      if (selected("robustness"))
        for (LesionTiming tm : timings)
          for (int pc = 10; pc <= 90; pc += 10)
            for (int sd = 1; sd <= seeds; ++sd)
              for (int sub = 0; sub < subsets; ++sub)
                add("robustness", K("robustness", Key(p, b), ToString(tm), "percent=" + Int(pc), sd, "subset=" + Int(sub)),
                    [=] { return Robustness(p, b, tm, pc, sd, sub); });
      // Beyond the paper. Recovery on MuJoCo anneals through many unstable closed loops (~3 s a
      // run): two unit subsets per seed there keep the full study within its 10-minute budget.
      // The quick run keeps every experiment on both backends, smaller on MuJoCo: one seed, and
      // for recovery one lesion size (50 %) at each timing.
      const bool mj = b == BackendKind::kMujoco;
      const int beyond_seeds = opt.quick && mj ? 1 : seeds;
      const int rec_subsets = mj ? std::min(subsets, 2) : subsets;
      const std::vector<int> rec_percents = opt.quick && mj ? std::vector<int>{50} : std::vector<int>{20, 50, 80};
      if (selected("recovery") && p->open_loop_unstable())
        for (LesionTiming tm : timings)
          for (int pc : rec_percents)
            for (int sd = 1; sd <= beyond_seeds; ++sd)
              for (int sub = 0; sub < rec_subsets; ++sub)
                add("recovery", K("recovery", Key(p, b), ToString(tm), "percent=" + Int(pc), sd, "subset=" + Int(sub)),
                    [=] { return Robustness(p, b, tm, pc, sd, sub, true); });
      if (selected("samples"))
        for (Strategy st : {Strategy::kPaper, Strategy::kReuse})
          for (int sd = 1; sd <= beyond_seeds; ++sd) add("samples", K("samples", Key(p, b), ToString(st), sd), [=] { return Samples(p, b, st, sd); });
      if (selected("anneal") && p->open_loop_unstable())
        for (int sd = 1; sd <= beyond_seeds; ++sd) add("anneal", K("anneal", ToString(b), sd), [=] { return AnnealFromZeroRun(p, b, sd); });
    }
  if (selected("threshold"))
    for (const PlantSpec* p : plants)
      for (int n : {2, 4, 6, 8, 10, 12, 16})
        for (int off : {-1, 0}) add("threshold", K("threshold", p->name(), "n=" + Int(n), "offset=" + Int(off)), [=] { return Threshold(p, n, off); });
  return runs;
}

std::string ReproduceJournalFingerprint() { return ContentHash("epinet reproduce journal 1|" + version() + "|" + git_commit()); }

void WriteTables(const ReproduceOptions& opt, const std::vector<std::string>& experiments,
                 const std::vector<TableRows>& results, const std::vector<size_t>& mine, size_t runs_total,
                 double wall_s, long mujoco_warnings, long runs_resumed) {
  TableSetSpec spec;
  spec.dir = opt.out;
  spec.schemas = &ReproduceSchemas();
  spec.runs_total = runs_total;
  spec.shard_index = opt.shard_index;
  spec.shard_count = opt.shard_count;
  spec.fields["quick"] = opt.quick;
  spec.fields["backends"] = opt.backends;
  spec.fields["experiments"] = experiments;
  // What the convergence runs' claims rest on beyond the paper's settings (the report names it).
  if (std::find(experiments.begin(), experiments.end(), "convergence") != experiments.end()) {
    nlohmann::json departures = nlohmann::json::object();
    for (const PlantSpec* p : PaperPlants())
      for (BackendKind b : opt.backends)
        departures[Key(p, b)] = PaperDepartures(Resolve(Base(p, b, 1)));
    spec.fields["departures"] = departures;
  }
  spec.fields["mujoco_warnings"] = mujoco_warnings;
  spec.fields["wall_s"] = wall_s;
  if (runs_resumed >= 0) {
    spec.fields["runs_resumed"] = runs_resumed;
    spec.fields["journal"] = kJournalFile;
  }
  WriteTableSet(spec, results, mine);
}

ReproduceStats RunReproduce(const ReproduceOptions& opt) {
  const std::vector<ExperimentRun> runs = PlanRuns(opt);
  // Diverging policies (a lesion, a large start) make MuJoCo warn about unstable simulations;
  // the runs detect divergence from the state, so the warnings are counted, not printed.
  CountMujocoWarnings();
  const long warnings_before = MujocoWarningCount();
  std::vector<PlannedRun> plan;
  std::set<std::string> experiments;
  for (const ExperimentRun& r : runs) {
    plan.push_back({r.experiment, r.key, r.experiment, r.run});
    experiments.insert(r.experiment);
  }
  // The journal: every finished run's rows, so that a killed run can be resumed (docs/journal.md).
  EnsureDirectory(opt.out);
  RunnerOptions ro;
  ro.dir = opt.out;
  ro.fingerprint = ReproduceJournalFingerprint();
  ro.imports = opt.journal_imports;
  ro.schemas = &ReproduceSchemas();
  ro.shard_index = opt.shard_index;
  ro.shard_count = opt.shard_count;
  ro.pool = {"reproduce", opt.jobs, opt.progress};
  const RunnerOutcome out = RunJournaled(plan, ro);
  WriteTables(opt, {experiments.begin(), experiments.end()}, out.results, out.mine, runs.size(), out.wall_s,
              MujocoWarningCount() - warnings_before, static_cast<long>(out.resumed));
  ReproduceStats stats;
  stats.runs = static_cast<int>(out.mine.size());
  stats.resumed = static_cast<int>(out.resumed);
  stats.journal = out.journal;
  return stats;
}

std::string MakeReport(const std::string& dir) { return RunScript("report.py", dir); }

}  // namespace epinet
