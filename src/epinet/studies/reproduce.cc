#include "epinet/studies/reproduce.h"

#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <mutex>
#include <numeric>
#include <set>
#include <sstream>

#include "epinet/learning/least_squares.h"
#include "epinet/learning/quadratic_features.h"
#include "epinet/backends/factory.h"
#include "epinet/studies/beyond_paper.h"
#include "epinet/studies/run_pool.h"
#include "epinet/setup/settings.h"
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
                                                 "anneal"};
  return names;
}

const std::map<std::string, std::string>& TableHeaders() {
  static const std::map<std::string, std::string> h = {
      {"convergence", "plant,backend,seed,k,W_rel_err,J_ratio_minus_1,H_eval_err,dH_rel,status"},
      {"heatmap", "plant,backend,matrix,i,j,value"},
      {"w_elements", "plant,backend,k,element,value,optimum"},
      {"activity", "plant,backend,t,unit,x"},
      {"trajectories", "plant,backend,controller,t,time,q1,q2"},
      {"episode_length", "plant,backend,n,p,T,T_over_p,seed,status,W_rel_err,iterations"},
      {"threshold", "plant,n,p,T,T_minus_p,status,W_rel_err"},
      {"discount", "plant,backend,gamma,W_star_task_success,W_star_final_error,W_star_rho,learned_status,"
                   "learned_W_rel_err,learned_task_success"},
      {"discount_cost", "plant,backend,gamma,t,cost"},
      {"exploration", "plant,backend,sigma2,seed,status,W_rel_err,iterations,task_success"},
      {"exploration_w", "plant,backend,sigma2,seed,element,value,optimum"},
      {"lesion_timing", "plant,backend,timing,k,lesioned,rel_to_intact_opt,rel_to_lesioned_opt"},
      {"lesion_trajectories", "plant,backend,timing,condition,t,time,q1,q2"},
      {"robustness", "plant,backend,timing,percent,seed,subset,units,status,task_success,dare_task_success,W_rel_err"},
      {"recovery", "plant,backend,timing,percent,seed,subset,units,status,task_success,dare_task_success,W_rel_err"},
      {"samples", "plant,backend,strategy,seed,k,samples,W_rel_err"},
      {"anneal", "backend,seed,k,gamma,samples,W_rel_err,status,task_success"},
      {"gap", "controller,plant,theta0_deg,success,max_abs_theta_deg,cost"},
      {"gap_training", "controller,backend,theta0_max_deg,status,iterations,W_rel_err,W_rel_err_paper,task_success"},
      {"gap_openloop", "theta0_deg,mujoco_deg,linearised_deg,euler_deg"},
      {"gap_trajectories", "controller,plant,theta0_deg,time,theta_deg"},
  };
  return h;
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

namespace {

// The CSV text of every table with rows among the runs `which` (run i's rows under id i).
std::map<std::string, std::string> TableTexts(const std::vector<TableRows>& results, const std::vector<size_t>& which) {
  std::map<std::string, std::ostringstream> tables;
  for (size_t i : which)
    for (const auto& [table, rows] : results[i])
      for (const auto& row : rows) tables[table] << i << ',' << row << '\n';
  std::map<std::string, std::string> text;
  for (auto& [table, body] : tables) text[table] = body.str();
  return text;
}

void WriteTableFile(const std::string& dir, const std::string& table, const std::string& body) {
  WriteFileAtomic(dir + "/" + table + ".csv", "run," + TableHeaders().at(table) + "\n" + body);
}

// The journal record of a run and back (docs/journal.md). A record that does not have this
// form is treated as missing: its run is computed again.
nlohmann::json RunRecord(const std::string& experiment, const TableRows& rows) {
  nlohmann::json tables = nlohmann::json::object();
  for (const auto& [table, r] : rows) tables[table] = r;
  return {{"experiment", experiment}, {"tables", tables}};
}
bool FromRecord(const nlohmann::json& v, const std::string& experiment, TableRows& out) {
  if (!v.is_object() || v.value("experiment", "") != experiment || !v.contains("tables") || !v["tables"].is_object())
    return false;
  TableRows t;
  for (const auto& [table, rows] : v["tables"].items()) {
    if (!TableHeaders().count(table) || !rows.is_array()) return false;
    std::vector<std::string>& dst = t[table];
    const size_t commas = static_cast<size_t>(std::count(TableHeaders().at(table).begin(), TableHeaders().at(table).end(), ','));
    for (const auto& r : rows) {
      if (!r.is_string()) return false;
      const std::string& line = r.get_ref<const std::string&>();
      if (line.find('\n') != std::string::npos || static_cast<size_t>(std::count(line.begin(), line.end(), ',')) != commas)
        return false;
      dst.push_back(line);
    }
  }
  out = std::move(t);
  return true;
}

}  // namespace

std::string ReproduceJournalFingerprint() { return ContentHash("epinet reproduce journal 1|" + version() + "|" + git_commit()); }

void WriteTables(const ReproduceOptions& opt, const std::vector<std::string>& experiments,
                 const std::vector<TableRows>& results, const std::vector<size_t>& mine, size_t runs_total,
                 double wall_s, long mujoco_warnings, long runs_resumed) {
  EnsureDirectory(opt.out);
  json manifest;
  manifest["version"] = version();
  manifest["git_commit"] = git_commit();
  manifest["quick"] = opt.quick;
  manifest["backends"] = opt.backends;
  manifest["experiments"] = experiments;
  manifest["shard_index"] = opt.shard_index;
  manifest["shard_count"] = opt.shard_count;
  manifest["runs_total"] = runs_total;
  manifest["runs_in_shard"] = mine.size();
  std::vector<std::string> written;
  json row_counts = json::object();
  json hashes = json::object();
  for (const auto& [table, text] : TableTexts(results, mine)) {
    WriteTableFile(opt.out, table, text);
    written.push_back(table);
    row_counts[table] = std::count(text.begin(), text.end(), '\n');
    hashes[table + ".csv"] = ContentHash("run," + TableHeaders().at(table) + "\n" + text);
  }
  manifest["tables"] = written;
  manifest["rows"] = row_counts;
  manifest["files"] = hashes;
  {
    std::set<size_t> with_rows;
    for (size_t i : mine)
      for (const auto& [table, rows] : results[i])
        if (!rows.empty()) with_rows.insert(i);
    manifest["runs_with_rows"] = with_rows.size();
  }
  manifest["mujoco_warnings"] = mujoco_warnings;
  manifest["wall_s"] = wall_s;
  if (runs_resumed >= 0) {
    manifest["runs_resumed"] = runs_resumed;
    manifest["journal"] = "journal.jsonl";
  }
  WriteFileAtomic(opt.out + "/manifest.json", manifest.dump(2) + "\n");
}

ReproduceStats RunReproduce(const ReproduceOptions& opt) {
  const std::vector<ExperimentRun> runs = PlanRuns(opt);
  // Diverging policies (a lesion, a large start) make MuJoCo warn about unstable simulations;
  // the runs detect divergence from the state, so the warnings are counted, not printed.
  CountMujocoWarnings();
  const long warnings_before = MujocoWarningCount();
  std::vector<size_t> mine;
  for (size_t i = 0; i < runs.size(); ++i)
    if (static_cast<int>(i % opt.shard_count) == opt.shard_index) mine.push_back(i);
  std::vector<TableRows> results(runs.size());

  // The journal: every finished run's rows, so that a killed run can be resumed (docs/journal.md).
  EnsureDirectory(opt.out);
  ReproduceStats stats;
  Journal journal(opt.out + "/journal.jsonl", ReproduceJournalFingerprint());
  for (const std::string& other : opt.journal_imports) journal.Import(other);
  std::vector<size_t> todo;
  std::map<std::string, size_t> remaining;  // experiment → runs of this shard not yet finished
  for (size_t i : mine) {
    const nlohmann::json* rec = journal.Find(runs[i].key);
    if (rec && FromRecord(*rec, runs[i].experiment, results[i])) {
      ++stats.resumed;
      continue;
    }
    todo.push_back(i);
    ++remaining[runs[i].experiment];
  }
  stats.journal = journal.counts();
  std::set<std::string> experiments;
  for (const auto& r : runs) experiments.insert(r.experiment);
  std::map<std::string, std::vector<size_t>> runs_of;  // this shard's runs of each experiment
  for (size_t i : mine) runs_of[runs[i].experiment].push_back(i);
  std::mutex write_mutex;
  // An experiment's tables are written into the staging directory as soon as its last run ends.
  auto write_experiment = [&](const std::string& e) {
    for (const auto& [table, text] : TableTexts(results, runs_of[e])) WriteTableFile(opt.out, table, text);
  };
  for (const auto& [e, idx] : runs_of)
    if (!remaining.count(e)) write_experiment(e);  // wholly resumed

  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<std::string> run_errors = RunPool(todo.size(), {"reproduce", opt.jobs, opt.progress}, [&](size_t j) {
    const size_t i = todo[j];
    results[i] = runs[i].run();
    journal.Append(runs[i].key, RunRecord(runs[i].experiment, results[i]));
    std::lock_guard<std::mutex> lock(write_mutex);
    if (--remaining[runs[i].experiment] == 0) write_experiment(runs[i].experiment);
    return runs[i].experiment;
  });
  for (size_t j = 0; j < todo.size(); ++j)
    if (!run_errors[j].empty())
      throw std::runtime_error("run " + std::to_string(todo[j]) + " (" + runs[todo[j]].experiment + "): " + run_errors[j]);

  std::vector<std::string> keys;
  for (size_t i : mine) keys.push_back(runs[i].key);
  journal.Compact(keys);  // the finished set's journal: its runs in run order
  WriteTables(opt, {experiments.begin(), experiments.end()}, results, mine, runs.size(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
              MujocoWarningCount() - warnings_before, static_cast<long>(stats.resumed));
  stats.runs = static_cast<int>(mine.size());
  return stats;
}

namespace {

[[noreturn]] void MergeFail(const std::string& msg) { throw ConfigError(msg); }

// A shard's kind: "reproduce" (no "kind" key, as reproduce writes it) or "sweep" (sweep.h).
std::string ManifestKind(const json& m, const std::string& path) {
  if (!m.is_object()) MergeFail(path + ": not a JSON object");
  if (!m.contains("kind")) return "reproduce";
  if (!m["kind"].is_string() || (m["kind"] != "sweep" && m["kind"] != "reproduce"))
    MergeFail(path + ": key \"kind\" must be \"reproduce\" or \"sweep\", got " + m["kind"].dump());
  return m["kind"].get<std::string>();
}

// The CSV header (without "run,") of a table of this shard: reproduce's fixed tables, or the
// headers a sweep records in its manifest (its columns are the grid's axes).
std::string ShardHeader(const json& m, const std::string& table) {
  if (m.contains("kind") && m["kind"] == "sweep") return m["headers"][table].get<std::string>();
  return TableHeaders().at(table);
}

// The fields of a manifest that merge relies on, with their types (a shard's manifest.json).
void CheckManifestSchema(const json& m, const std::string& path) {
  const bool sweep = ManifestKind(m, path) == "sweep";
  auto need = [&](const char* key, bool ok, const char* type) {
    if (!m.contains(key)) MergeFail(path + ": missing key \"" + key + "\"");
    if (!ok) MergeFail(path + ": key \"" + key + "\" must be " + type + ", got " + m[key].dump());
  };
  if (sweep) {
    need("grid_digest", m.contains("grid_digest") && m["grid_digest"].is_string(), "a string");
    need("headers", m.contains("headers") && m["headers"].is_object(), "an object {table: header}");
    need("columns", m.contains("columns") && m["columns"].is_array(), "an array");
    for (const auto& [t, h] : m["headers"].items())
      if (!h.is_string() || h.get<std::string>().empty()) MergeFail(path + ": header of table \"" + t + "\" must be a string");
  } else {
    need("quick", m.contains("quick") && m["quick"].is_boolean(), "true or false");
    need("backends", m.contains("backends") && m["backends"].is_array(), "an array");
    need("experiments", m.contains("experiments") && m["experiments"].is_array(), "an array");
  }
  need("shard_index", m.contains("shard_index") && m["shard_index"].is_number_integer(), "an integer");
  need("shard_count", m.contains("shard_count") && m["shard_count"].is_number_integer(), "an integer");
  need("runs_total", m.contains("runs_total") && m["runs_total"].is_number_integer(), "an integer");
  need("runs_in_shard", m.contains("runs_in_shard") && m["runs_in_shard"].is_number_integer(), "an integer");
  need("tables", m.contains("tables") && m["tables"].is_array(), "an array of table names");
  need("rows", m.contains("rows") && m["rows"].is_object(), "an object {table: row count}");
  need("runs_with_rows", m.contains("runs_with_rows") && m["runs_with_rows"].is_number_unsigned(), "a count");
  const long long count = m["shard_count"].get<long long>(), index = m["shard_index"].get<long long>();
  const long long total = m["runs_total"].get<long long>();
  if (count < 1 || count > 1000000) MergeFail(path + ": shard_count must lie in [1, 1000000], got " + std::to_string(count));
  if (index < 0 || index >= count)
    MergeFail(path + ": shard_index " + std::to_string(index) + " is outside [0, " + std::to_string(count) + ")");
  if (total < 0 || total > 100000000) MergeFail(path + ": runs_total out of range");
  for (const auto& t : m["tables"]) {
    if (!t.is_string() || !(sweep ? m["headers"].contains(t.get<std::string>()) : TableHeaders().count(t.get<std::string>())))
      MergeFail(path + ": unknown table " + t.dump() + " in \"tables\"");
    if (!m["rows"].contains(t.get<std::string>()) || !m["rows"][t.get<std::string>()].is_number_unsigned())
      MergeFail(path + ": \"rows\" has no count for table " + t.dump());
  }
}

}  // namespace

json MergeShards(const std::vector<std::string>& dirs, const std::string& out, bool allow_partial) {
  if (dirs.empty()) throw ConfigError("merge needs at least one shard directory");
  json first;
  std::string first_path;
  std::set<long long> shards;
  std::map<long long, std::string> run_owner;  // run id → the file:line that has it
  std::map<std::string, std::vector<std::pair<long long, std::string>>> rows;
  std::set<std::string> seen_dirs;
  long long runs_merged = 0;
  for (const auto& d : dirs) {
    std::error_code ec;
    const std::string canon = std::filesystem::weakly_canonical(d, ec).string();
    if (!seen_dirs.insert(ec ? d : canon).second) MergeFail(d + " is given twice");
    const std::string mpath = d + "/manifest.json";
    if (!std::filesystem::is_regular_file(mpath, ec)) MergeFail(d + " is not a reproduce output (no manifest.json)");
    const json m = ReadJsonFile(mpath);
    CheckManifestSchema(m, mpath);
    if (first.is_null()) {
      first = m;
      first_path = mpath;
    }
    if (ManifestKind(m, mpath) != ManifestKind(first, first_path))
      MergeFail(mpath + ": a " + ManifestKind(m, mpath) + " shard, but " + first_path + " is a " +
                ManifestKind(first, first_path) + " shard");
    const bool sweep = ManifestKind(m, mpath) == "sweep";
    // The settings every shard must share: reproduce's options, or the sweep's grid.
    const std::vector<const char*> same = sweep ? std::vector<const char*>{"grid_digest", "headers", "columns", "shard_count", "runs_total"}
                                                : std::vector<const char*>{"quick", "backends", "experiments", "shard_count", "runs_total"};
    if (sweep)
      for (const auto& [t, h] : m["headers"].items()) {
        (void)h;
        rows[t];  // a sweep's tables are written even when a shard has no rows
      }
    for (const char* k : same)
      if (m[k] != first[k])
        MergeFail(mpath + ": \"" + k + "\" is " + m[k].dump() + ", but " + first_path + " has " + first[k].dump());
    const long long index = m["shard_index"].get<long long>(), count = m["shard_count"].get<long long>();
    const long long total = m["runs_total"].get<long long>();
    if (!shards.insert(index).second) MergeFail(mpath + ": shard " + std::to_string(index + 1) + " is given twice");
    const long long expected_runs = total / count + (index < total % count ? 1 : 0);
    if (m["runs_in_shard"].get<long long>() != expected_runs)
      MergeFail(mpath + ": runs_in_shard is " + m["runs_in_shard"].dump() + ", shard " + std::to_string(index + 1) + "/" +
                std::to_string(count) + " of " + std::to_string(total) + " runs has " + std::to_string(expected_runs));
    runs_merged += m["runs_in_shard"].get<long long>();
    std::set<long long> ids_here;
    for (const auto& table_j : m["tables"]) {
      const std::string table = table_j.get<std::string>();
      const std::string cpath = d + "/" + table + ".csv";
      std::ifstream csv(cpath, std::ios::binary);
      if (!std::filesystem::is_regular_file(cpath, ec)) MergeFail("missing " + cpath + " (listed in " + mpath + ")");
      if (!csv) MergeFail("cannot read " + cpath);
      std::string text((std::istreambuf_iterator<char>(csv)), std::istreambuf_iterator<char>());
      if (text.empty()) MergeFail(cpath + ": empty file (expected the header line)");
      if (text.back() != '\n') MergeFail(cpath + ": the last line is cut off (no final newline)");
      std::istringstream lines(text);
      std::string line;
      std::getline(lines, line);
      const std::string header = "run," + ShardHeader(m, table);
      if (line != header) MergeFail(cpath + ":1: header is \"" + line + "\", expected \"" + header + "\"");
      const size_t columns = static_cast<size_t>(std::count(header.begin(), header.end(), ',')) + 1;
      long long n = 0;
      for (int lineno = 2; std::getline(lines, line); ++lineno) {
        const std::string at = cpath + ":" + std::to_string(lineno);
        if (line.empty()) MergeFail(at + ": empty line");
        const size_t fields = static_cast<size_t>(std::count(line.begin(), line.end(), ',')) + 1;
        if (fields != columns)
          MergeFail(at + ": " + std::to_string(fields) + " fields, the header has " + std::to_string(columns));
        const std::string id_text = line.substr(0, line.find(','));
        long long id = -1;
        try {
          id = ParseInteger(id_text, "run id", 0, total - 1);
        } catch (const ConfigError&) {
          MergeFail(at + ": run id \"" + id_text + "\" is not an integer in [0, " + std::to_string(total) + ")");
        }
        if (id % count != index)
          MergeFail(at + ": run " + std::to_string(id) + " does not belong to shard " + std::to_string(index + 1) + "/" +
                    std::to_string(count));
        if (ids_here.insert(id).second) {
          const auto [it, fresh] = run_owner.emplace(id, at);
          if (!fresh) MergeFail(at + ": run " + std::to_string(id) + " is also in " + it->second);
        }
        rows[table].push_back({id, line});
        ++n;
      }
      const long long declared = m["rows"][table].get<long long>();
      if (n != declared)
        MergeFail(cpath + ": " + std::to_string(n) + " rows, " + mpath + " records " + std::to_string(declared));
    }
    if (static_cast<long long>(ids_here.size()) != m["runs_with_rows"].get<long long>())
      MergeFail(d + ": rows of " + std::to_string(ids_here.size()) + " runs, " + mpath + " records " +
                m["runs_with_rows"].dump() + " runs with rows");
  }
  const long long count = first["shard_count"].get<long long>();
  std::vector<long long> missing;
  for (long long k = 0; k < count; ++k)
    if (!shards.count(k)) missing.push_back(k + 1);
  if (!missing.empty() && !allow_partial) {
    std::string list;
    for (size_t i = 0; i < missing.size() && i < 10; ++i) list += (i ? ", " : "") + std::to_string(missing[i]);
    MergeFail(std::to_string(missing.size()) + " of " + std::to_string(count) + " shards missing (shard " + list +
              (missing.size() > 10 ? ", ..." : "") + "); pass --allow-partial to merge fewer");
  }
  EnsureDirectory(out);
  std::vector<std::string> written;
  json row_counts = json::object(), hashes = json::object();
  for (auto& [table, r] : rows) {
    std::stable_sort(r.begin(), r.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::ostringstream body;
    body << "run," << ShardHeader(first, table) << '\n';
    for (const auto& x : r) body << x.second << '\n';
    WriteFileAtomic(out + "/" + table + ".csv", body.str());
    written.push_back(table);
    row_counts[table] = r.size();
    hashes[table + ".csv"] = ContentHash(body.str());
  }
  json m = first;
  // A merged set has no journal of its own (its shards have theirs) and its own file hashes.
  m.erase("journal");
  m.erase("runs_resumed");
  m["files"] = hashes;
  m["shard_index"] = 0;
  m["merged_from"] = dirs;
  m["shard_count"] = 1;
  m["tables"] = written;
  m["rows"] = row_counts;
  m["runs_with_rows"] = run_owner.size();
  m["runs_in_shard"] = runs_merged;
  m["partial"] = !missing.empty();
  if (!missing.empty()) {
    m["missing_shards"] = missing;
    m["merged_shard_count"] = count;
  }
  WriteFileAtomic(out + "/manifest.json", m.dump(2) + "\n");
  return m;
}

std::string MakeReport(const std::string& dir) { return RunScript("report.py", dir); }

}  // namespace epinet
