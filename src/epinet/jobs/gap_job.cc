#include "epinet/jobs/gap_job.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

#include "epinet/backends/linear_backend.h"
#include "epinet/core/io.h"
#include "epinet/core/paths.h"
#include "epinet/core/subprocess.h"
#include "epinet/core/math.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/models/linear_plant.h"
#include "epinet/known_model/lqr.h"
#include "epinet/backends/mujoco_backend.h"
#include "epinet/core/closed_loop.h"
#include "epinet/core/format.h"
#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"

namespace epinet {
namespace {

struct Controller {
  std::string name;
  Eigen::MatrixXd W;
};

struct EpisodeOutcome {
  bool success = false;
  double max_abs_theta_deg = 0.0, cost = 0.0;
  std::vector<double> theta_deg;
};

// Noise-free episode u = W Ω from Ω0 (RunClosedLoop), recording the plant's gap quantity (θ in
// degrees for the cart-pole). Ends early on a fall or divergence (the rest of the episode would
// only cost time).
EpisodeOutcome RunEpisode(Plant& plant, const Problem& pr, const Eigen::MatrixXd& W, const Eigen::VectorXd& Omega0) {
  const Settings& s = pr.settings;
  const PlantSpec& spec = pr.plant();
  EpisodeOutcome out;
  ClosedLoopOptions o;
  o.steps = s.T;
  o.cost = &pr.cost;
  o.divergence_bound = s.divergence_bound;
  o.observe = [&](int, const Eigen::VectorXd& Omega) {
    const double q = spec.GapQuantity(s, Omega);
    out.theta_deg.push_back(q);
    out.max_abs_theta_deg = std::max(out.max_abs_theta_deg, std::abs(q));
  };
  o.stop = spec.Fell(s);
  const ClosedLoopResult r = RunClosedLoop(plant, W, Omega0, o);
  if (r.diverged) out.max_abs_theta_deg = std::numeric_limits<double>::infinity();
  if (r.diverged || r.stopped) {
    out.cost = std::numeric_limits<double>::infinity();
    return out;
  }
  out.cost = r.cost;
  out.success = spec.GapSuccess(s, r.Omega);
  return out;
}

json LearnInfo(const LearnReport& r) {
  return {{"status", ToString(r.learn.status)},
          {"message", r.learn.message},
          {"iterations", r.learn.iterations},
          {"W_rel_err", r.W_rel_err},
          {"W_rel_err_paper", r.W_rel_err_paper},
          {"task_success", r.task.success},
          {"trained_theta0_max", r.problem.settings.theta0_max_deg},
          {"trained_sigma2", r.problem.settings.sigma2}};
}

}  // namespace

GapResult RunGapStudy(const Config& base, const GapSettings& g) {
  if (!(g.theta0_step_deg > 0) || !(g.theta0_max_deg >= 0) || g.theta0_max_deg >= 180)
    throw ConfigError("the theta0 grid needs a positive step and a maximum in [0, 180) degrees");
  GapResult res;
  res.plant = base.values.plant;
  const PlantSpec& spec = FindPlant(base.values.plant);
  const GapAxis axis = spec.Gap();

  // The controllers learned on the linear model and the study's MuJoCo plant: the paper's
  // settings on each backend (its training range θ0 ≤ 10° for the cart-pole), the rest of the
  // user's config as given.
  Config lin_c = base, mj_c = base;
  lin_c.Set("backend", ToString(BackendKind::kLinear));
  mj_c.Set("backend", ToString(BackendKind::kMujoco));
  lin_c.given.erase("W0");
  mj_c.given.erase("W0");
  if (axis.train_range_linear > 0) {
    lin_c.Set("theta0_max", axis.train_range_linear);
    mj_c.Set("theta0_max", axis.train_range_linear);
  }
  ResolveOptions linear_options;
  linear_options.allow_unused_keys = true;  // the config's MuJoCo keys (model, joints, ...) are for mj_c
  const Settings lin_s = Resolve(lin_c, linear_options), mj_s = Resolve(mj_c);

  const MujocoBackend backend(mj_s);
  Rng rng(mj_s.seed);
  Problem pr = BuildProblem(mj_s, rng);  // same seed ⇒ same b as the learn runs below
  backend.Prepare(pr);
  const AugmentedSystem paper = pr.PaperSystem(), ref = pr.ReferenceSystem();

  std::vector<Controller> controllers;
  controllers.push_back({"W_star_paper", DiscountedDare(paper.A, paper.B, pr.cost.Q, pr.cost.R, mj_s.gamma).W});
  controllers.push_back({"W_star_mujoco", DiscountedDare(ref.A, ref.B, pr.cost.Q, pr.cost.R, mj_s.gamma).W});

  json training = json::object();
  {
    const LearnReport r = RunLearn(lin_s, LinearBackend());
    json info = LearnInfo(r);
    info["backend"] = "linear";
    info["theta0_max"] = lin_s.theta0_max_deg;
    training["learned_linear"] = info;
    if (r.learn.W.allFinite()) controllers.push_back({"learned_linear", r.learn.W});
  }
  const bool ranged = axis.sweep;  // controllers learned on MuJoCo per training range
  const std::vector<double> ranges = ranged ? g.train_theta0_max_deg : std::vector<double>{0.0};
  for (double range : ranges) {
    Config c = mj_c;
    std::string name = "learned_mujoco";
    if (ranged) {
      c.Set("theta0_max", range);
      name = Format("learned_mujoco_%gdeg", range);
    }
    const Settings s = Resolve(c);
    const LearnReport r = RunLearn(s, backend);
    json info = LearnInfo(r);
    info["backend"] = "mujoco";
    if (ranged) info["theta0_max"] = range;
    const Controller& star = controllers[1];
    info["W_rel_err_vs_W_star_mujoco"] = (r.learn.W - star.W).norm() / star.W.norm();
    // The run's last W is usable only if it still balances the linearisation (a run that fell
    // may end on a destabilising W; it is reported, not studied).
    const bool usable = r.learn.W.allFinite() && IsAdmissible(ref.A, ref.B, r.learn.W, mj_s.gamma);
    info["used_in_study"] = usable;
    training[name] = info;
    if (usable) controllers.push_back({name, r.learn.W});
  }

  // Plants: the paper's linear model and MuJoCo, with the same b.
  LinearPlant linear(pr.paper, pr.b, mj_s.dt);
  std::unique_ptr<MujocoPlant> mujoco = backend.MakeMujocoPlant(pr);
  std::vector<std::pair<std::string, Plant*>> plants = {{"linear", &linear}, {"mujoco", mujoco.get()}};

  std::vector<double> grid;
  if (axis.sweep) {
    const int steps = static_cast<int>(std::floor(g.theta0_max_deg / g.theta0_step_deg + 1e-9));
    for (int i = 0; i <= steps; ++i) grid.push_back(i * g.theta0_step_deg);
  } else {
    grid.push_back(0.0);
  }
  json basins = json::object();
  const long long episodes = static_cast<long long>(controllers.size() * plants.size() * grid.size());
  long long done = 0;
  for (const Controller& c : controllers) {
    for (const auto& [pname, plant] : plants) {
      double basin = -1.0, largest = -1.0;
      bool contiguous = true;
      for (double th0 : grid) {
        const Eigen::VectorXd Omega0 = TaskInitialState(pr, th0);
        EpisodeOutcome o = RunEpisode(*plant, pr, c.W, Omega0);
        res.rows.push_back({th0, c.name, pname, o.success, o.max_abs_theta_deg, o.cost});
        if (o.success) {
          largest = th0;
          if (contiguous) basin = th0;
        } else {
          contiguous = false;
        }
        for (double tt : g.trajectory_theta0_deg)
          if (axis.sweep && std::abs(tt - th0) < 1e-9)
            res.trajectories.push_back({th0, c.name, pname, std::move(o.theta_deg)});
        if (g.progress) g.progress(++done, episodes);
      }
      json b;
      b["max_balanced_theta0_deg"] = basin >= 0 ? json(basin) : json(nullptr);
      b["largest_balanced_theta0_deg"] = largest >= 0 ? json(largest) : json(nullptr);
      basins[c.name][pname] = b;
    }
  }

  // Open-loop divergence at zero force along the swept coordinate.
  json openloop = json::array();
  if (axis.sweep) {
    const int steps = static_cast<int>(std::lround(g.openloop_horizon_s / mj_s.dt));
    const DiscretePlant zoh = backend.linearization().zoh;
    for (double th0 : g.openloop_theta0_deg) {
      OpenLoopRow row;
      row.theta0_deg = th0;
      const Eigen::VectorXd Omega0 = TaskInitialState(pr, th0);
      mujoco->Reset(Omega0);
      Eigen::VectorXd O = Omega0;
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(pr.n);
      for (int t = 0; t < steps; ++t) O = mujoco->Step(zero);
      row.mujoco_deg = O(axis.coordinate) / kDeg;
      Eigen::Vector4d sz = Omega0.head(4), se = Omega0.head(4);
      for (int t = 0; t < steps; ++t) {
        sz = zoh.Ad * sz;
        se = pr.paper.Ad * se;
      }
      row.linearised_deg = sz(axis.coordinate) / kDeg;
      row.euler_deg = se(axis.coordinate) / kDeg;
      res.openloop.push_back(row);
      openloop.push_back({{"theta0_deg", th0},
                          {"mujoco_deg", row.mujoco_deg},
                          {"linearised_deg", row.linearised_deg},
                          {"euler_deg", row.euler_deg},
                          {"linearised_error_deg", row.linearised_error_deg()},
                          {"euler_error_deg", row.euler_error_deg()}});
    }
  }

  json& sm = res.summary;
  sm["plant"] = spec.name();
  sm["seed"] = mj_s.seed;
  sm["T"] = mj_s.T;
  sm["dt"] = mj_s.dt;
  sm["model"] = backend.model_path();
  sm["substeps"] = backend.linearization().substeps;
  sm["success_rule"] = axis.success_rule;
  sm["fall_angle_deg"] = mj_s.fall_angle_deg;
  if (axis.sweep) sm["theta0_grid_deg"] = {{"max", g.theta0_max_deg}, {"step", g.theta0_step_deg}};
  sm["basins"] = basins;
  sm["training"] = training;
  sm["rho_closed_loop_on_mujoco_linearisation"] = json::object();
  for (const Controller& c : controllers)
    sm["rho_closed_loop_on_mujoco_linearisation"][c.name] = SpectralRadius(ref.A + ref.B * c.W);
  sm["W_star_paper_vs_W_star_mujoco"] = (controllers[0].W - controllers[1].W).norm() / controllers[1].W.norm();
  if (axis.sweep) {
    sm["openloop"] = openloop;
    sm["openloop_horizon_s"] = g.openloop_horizon_s;
  }
  return res;
}

void WriteGapOutputs(const std::string& dir, const GapResult& r) {
  const double dt = r.summary["dt"].get<double>();
  EnsureDirectory(dir);
  const std::string d = dir + "/";
  std::ostringstream csv;
  csv << "theta0_deg,controller,plant,success,max_abs_theta_deg,cost\n";
  for (const GapRow& row : r.rows)
    csv << CsvNumber(row.theta0_deg) << ',' << row.controller << ',' << row.plant << ',' << (row.success ? 1 : 0) << ','
        << CsvNumber(row.max_abs_theta_deg) << ',' << CsvNumber(row.cost) << '\n';
  WriteFileAtomic(d + "gap.csv", csv.str());
  std::ostringstream tr;
  tr << "theta0_deg,controller,plant,step,t,theta_deg\n";
  for (const GapTrajectory& g : r.trajectories)
    for (size_t k = 0; k < g.theta_deg.size(); ++k)
      tr << CsvNumber(g.theta0_deg) << ',' << g.controller << ',' << g.plant << ',' << k << ','
         << CsvNumber(dt * static_cast<double>(k)) << ',' << CsvNumber(g.theta_deg[k]) << '\n';
  WriteFileAtomic(d + "gap_trajectories.csv", tr.str());
  std::ostringstream ol;
  ol << "theta0_deg,mujoco_deg,linearised_deg,euler_deg,linearised_error_deg,euler_error_deg\n";
  for (const OpenLoopRow& o : r.openloop)
    ol << CsvNumber(o.theta0_deg) << ',' << CsvNumber(o.mujoco_deg) << ',' << CsvNumber(o.linearised_deg) << ','
       << CsvNumber(o.euler_deg) << ',' << CsvNumber(o.linearised_error_deg()) << ','
       << CsvNumber(o.euler_error_deg()) << '\n';
  WriteFileAtomic(d + "openloop.csv", ol.str());
  WriteFileAtomic(d + "gap.json", r.summary.dump(2) + "\n");
}

std::string PlotGap(const std::string& dir) {
  const std::string e = RunScript("plot_gap.py", dir);
  return e.empty() ? e : e + ": gap.png not made (the CSV/JSON are written)";
}

std::string GapSummary(const GapResult& r) {
  std::ostringstream o;
  char buf[256];
  const json& sm = r.summary;
  if (!FindPlant(r.plant).Gap().sweep) {
    o << "epinet gap: " << r.plant << " (sanity check, no gap expected):";
    for (const auto& [c, per] : sm["basins"].items())
      for (const auto& [p, b] : per.items())
        o << " " << c << "/" << p << "=" << (b["max_balanced_theta0_deg"].is_null() ? "FAIL" : "ok");
    o << "\n";
    return o.str();
  }
  o << "epinet gap: " << r.plant << ", open loop at zero force, theta after " << sm["openloop_horizon_s"].get<double>() << " s\n";
  o << "  theta0   MuJoCo    exact lin.  (error)    paper Euler  (error)\n";
  for (const OpenLoopRow& x : r.openloop) {
    std::snprintf(buf, sizeof buf, "  %5.1f  %8.2f  %9.2f  (%+7.2f)  %9.2f  (%+7.2f)\n", x.theta0_deg, x.mujoco_deg,
                  x.linearised_deg, x.linearised_error_deg(), x.euler_deg, x.euler_error_deg());
    o << buf;
  }
  o << "  basin: largest theta0 (deg) up to which every start balances\n";
  o << "  controller                   linear    MuJoCo\n";
  for (const auto& [c, per] : sm["basins"].items()) {
    auto v = [&](const char* p) {
      const json& b = per[p]["max_balanced_theta0_deg"];
      return b.is_null() ? std::string("none") : [&] {
        char s[32];
        std::snprintf(s, sizeof s, "%g", b.get<double>());
        return std::string(s);
      }();
    };
    std::snprintf(buf, sizeof buf, "  %-26s %7s   %7s\n", c.c_str(), v("linear").c_str(), v("mujoco").c_str());
    o << buf;
  }
  for (const auto& [name, info] : sm["training"].items()) {
    std::snprintf(buf, sizeof buf, "  training %-24s %-10s after %2d episodes, W_rel_err %.2e%s\n", name.c_str(),
                  info["status"].get<std::string>().c_str(), info["iterations"].get<int>(),
                  info["W_rel_err"].get<double>(), info.value("used_in_study", true) ? "" : " (not used: not admissible)");
    o << buf;
  }
  return o.str();
}

}  // namespace epinet
