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

// Noise-free episode u = W Ω from Ω0; θ = Ω(1) for the cart-pole. Ends early on a fall or
// divergence (the rest of the episode would only cost time).
EpisodeOutcome RunEpisode(Plant& plant, const Problem& pr, const Eigen::MatrixXd& W, const Eigen::VectorXd& Omega0,
                          bool cartpole) {
  const Settings& s = pr.settings;
  EpisodeOutcome out;
  Eigen::VectorXd Omega = Omega0, u;
  plant.Reset(Omega);
  auto theta = [&](const Eigen::VectorXd& O) { return cartpole ? O(1) / kDeg : O.head(2).norm(); };
  out.theta_deg.push_back(theta(Omega));
  out.max_abs_theta_deg = std::abs(theta(Omega));
  bool failed = false;
  for (int t = 0; t < s.T; ++t) {
    u.noalias() = W * Omega;
    out.cost += Omega.dot(pr.cost.Q * Omega) + u.dot(pr.cost.R * u);
    Omega = plant.Step(u);
    if (!Omega.allFinite() || Omega.norm() > s.divergence_bound) {
      failed = true;
      out.max_abs_theta_deg = std::numeric_limits<double>::infinity();
      break;
    }
    const double th = theta(Omega);
    out.theta_deg.push_back(th);
    out.max_abs_theta_deg = std::max(out.max_abs_theta_deg, std::abs(th));
    if (cartpole && std::abs(th) > s.fall_angle_deg) {
      failed = true;
      break;
    }
  }
  if (failed) {
    out.cost = std::numeric_limits<double>::infinity();
    return out;
  }
  out.success = cartpole ? std::abs(out.theta_deg.back()) <= kCartPoleFinalAngleDeg
                         : Omega.head(2).norm() <= PointMassTaskBound(s);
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
  res.plant = base.plant;
  const bool cart = base.plant == PlantKind::kCartPole;

  // The controllers learned on the linear model and the study's MuJoCo plant: the paper's
  // settings on each backend (its training range θ0 ≤ 10° for the cart-pole), the rest of the
  // user's config as given.
  Config lin_c = base, mj_c = base;
  lin_c.backend = BackendKind::kLinear;
  mj_c.backend = BackendKind::kMujoco;
  lin_c.W0.reset();
  mj_c.W0.reset();
  if (cart) lin_c.theta0_max_deg = mj_c.theta0_max_deg = 10.0;
  const Settings lin_s = Resolve(lin_c), mj_s = Resolve(mj_c);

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
  const std::vector<double> ranges = cart ? g.train_theta0_max_deg : std::vector<double>{0.0};
  for (double range : ranges) {
    Config c = mj_c;
    std::string name = "learned_mujoco";
    if (cart) {
      c.theta0_max_deg = range;
      char buf[64];
      std::snprintf(buf, sizeof buf, "learned_mujoco_%gdeg", range);
      name = buf;
    }
    const Settings s = Resolve(c);
    const LearnReport r = RunLearn(s, backend);
    json info = LearnInfo(r);
    info["backend"] = "mujoco";
    if (cart) info["theta0_max"] = range;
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
  if (cart) {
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
        EpisodeOutcome o = RunEpisode(*plant, pr, c.W, Omega0, cart);
        res.rows.push_back({th0, c.name, pname, o.success, o.max_abs_theta_deg, o.cost});
        if (o.success) {
          largest = th0;
          if (contiguous) basin = th0;
        } else {
          contiguous = false;
        }
        for (double tt : g.trajectory_theta0_deg)
          if (cart && std::abs(tt - th0) < 1e-9) res.trajectories.push_back({th0, c.name, pname, std::move(o.theta_deg)});
        if (g.progress) g.progress(++done, episodes);
      }
      json b;
      b["max_balanced_theta0_deg"] = basin >= 0 ? json(basin) : json(nullptr);
      b["largest_balanced_theta0_deg"] = largest >= 0 ? json(largest) : json(nullptr);
      basins[c.name][pname] = b;
    }
  }

  // Open-loop divergence at zero force (cart-pole).
  json openloop = json::array();
  if (cart) {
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
      row.mujoco_deg = O(1) / kDeg;
      Eigen::Vector4d sz = Omega0.head(4), se = Omega0.head(4);
      for (int t = 0; t < steps; ++t) {
        sz = zoh.Ad * sz;
        se = pr.paper.Ad * se;
      }
      row.linearised_deg = sz(1) / kDeg;
      row.euler_deg = se(1) / kDeg;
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
  sm["plant"] = ToString(base.plant);
  sm["seed"] = mj_s.seed;
  sm["T"] = mj_s.T;
  sm["dt"] = mj_s.dt;
  sm["model"] = backend.model_path();
  sm["substeps"] = backend.linearization().substeps;
  sm["success_rule"] = cart ? "final |theta| <= 0.5 deg, |theta| never above fall_angle, no divergence"
                            : "final distance to the target <= 5 % of |p_T|";
  sm["fall_angle_deg"] = mj_s.fall_angle_deg;
  if (cart) sm["theta0_grid_deg"] = {{"max", g.theta0_max_deg}, {"step", g.theta0_step_deg}};
  sm["basins"] = basins;
  sm["training"] = training;
  sm["rho_closed_loop_on_mujoco_linearisation"] = json::object();
  for (const Controller& c : controllers)
    sm["rho_closed_loop_on_mujoco_linearisation"][c.name] = SpectralRadius(ref.A + ref.B * c.W);
  sm["W_star_paper_vs_W_star_mujoco"] = (controllers[0].W - controllers[1].W).norm() / controllers[1].W.norm();
  if (cart) {
    sm["openloop"] = openloop;
    sm["openloop_horizon_s"] = g.openloop_horizon_s;
  }
  return res;
}

void WriteGapOutputs(const std::string& dir, const GapResult& r) {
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
         << CsvNumber(0.1 * static_cast<double>(k)) << ',' << CsvNumber(g.theta_deg[k]) << '\n';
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
  if (r.plant == PlantKind::kPointMass) {
    o << "epinet gap: pointmass (sanity check, no gap expected):";
    for (const auto& [c, per] : sm["basins"].items())
      for (const auto& [p, b] : per.items())
        o << " " << c << "/" << p << "=" << (b["max_balanced_theta0_deg"].is_null() ? "FAIL" : "ok");
    o << "\n";
    return o.str();
  }
  o << "epinet gap: cartpole, open loop at zero force, theta after " << sm["openloop_horizon_s"].get<double>() << " s\n";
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
