#include "epinet/jobs/joint_gap_job.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "epinet/backends/mujoco_backend.h"
#include "epinet/core/format.h"
#include "epinet/core/io.h"
#include "epinet/core/math.h"
#include "epinet/known_model/lqr.h"
#include "epinet/models/linear_plant.h"
#include "epinet/core/closed_loop.h"
#include "epinet/plants/problem.h"
#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"

namespace epinet {

JointGapResult RunJointGap(const Config& base, const JointGapSettings& g) {
  Config c = base;
  c.values.plant = AnyModelPlant().name();
  c.values.backend = BackendKind::kMujoco;
  const Settings s = Resolve(c);
  if (g.points < 1 || g.points > 10000) throw ConfigError("--points must lie in [1, 10000]");
  if (!(g.max >= 0) || !std::isfinite(g.max)) throw ConfigError("--max must be a non-negative number");
  MujocoBackend backend(s);
  const JointMapping& map = backend.mapping();
  int j = -1;
  if (!g.joint.empty()) {
    for (int i = 0; i < map.m(); ++i)
      if (map.joint_names[i] == g.joint) j = i;
    if (j < 0) throw ConfigError("joint \"" + g.joint + "\" is not a mapped joint of " + s.model);
  } else {
    for (int i = 0; i < map.m() && j < 0; ++i)
      if (s.joint_is_hinge[i]) j = i;
    if (j < 0) j = 0;
  }
  const bool hinge = s.joint_is_hinge[j];
  const double unit = hinge ? kDeg : 1.0;  // grid units → rad / m
  const double max = g.max > 0 ? g.max : (hinge ? 60.0 : 0.5);

  Rng rng(s.seed);
  Problem pr = BuildProblem(s, rng);
  backend.Prepare(pr);
  const AugmentedSystem ref = pr.ReferenceSystem();
  const Eigen::MatrixXd W = DiscountedDare(ref.A, ref.B, pr.cost.Q, pr.cost.R, s.gamma).W;
  std::unique_ptr<MujocoPlant> mujoco = backend.MakeMujocoPlant(pr);
  LinearPlant linear(pr.reference, pr.b, s.dt);
  const int m = s.m(), steps = pr.plant().task_steps(s);

  JointGapResult res;
  res.joint = map.joint_names[j];
  res.unit = hinge ? "deg" : "m";
  const std::function<bool(const Eigen::VectorXd&)> fall = pr.plant().Fell(s);
  for (int k = 1; k <= g.points; ++k) {
    const double delta = max * k / g.points;
    for (int which = 0; which < 2; ++which) {
      // The fall rule belongs to the nonlinear plant; the linearised model keeps its real values
      // (it only stops on divergence).
      Plant& plant = which == 0 ? static_cast<Plant&>(*mujoco) : static_cast<Plant&>(linear);
      const std::function<bool(const Eigen::VectorXd&)> fell = which == 0 ? fall : nullptr;
      Eigen::VectorXd Omega0 = Eigen::VectorXd::Zero(s.state_dim());
      Omega0(j) = delta * unit;
      const LimitCounts l0 = plant.limit_counts();
      double dev = 0.0;
      ClosedLoopOptions o;
      o.steps = steps;
      o.divergence_bound = s.divergence_bound;
      o.stop = fell;
      o.observe = [&](int t, const Eigen::VectorXd& Omega) {
        if (t > 0 && !(fell && fell(Omega))) dev = std::max(dev, std::abs(Omega(j)));
      };
      const ClosedLoopResult r = RunClosedLoop(plant, W, Omega0, o);
      const bool bad = r.diverged || r.stopped;
      const LimitCounts l1 = plant.limit_counts();
      JointGapRow row;
      row.delta = delta;
      row.plant = which == 0 ? "mujoco" : "linearised";
      row.limit_steps = (l1.ctrl_clamped - l0.ctrl_clamped) + (l1.joint_limit - l0.joint_limit);
      row.stopped_by = r.diverged ? "divergence" : r.stopped ? "fall" : "";
      row.final_rel = bad ? std::numeric_limits<double>::infinity() : r.Omega.head(m).norm() / (delta * unit);
      row.max_abs_dev = bad ? std::numeric_limits<double>::infinity() : std::max(dev, delta * unit) / unit;
      row.returned = !bad && row.limit_steps == 0 && row.final_rel <= pr.plant().return_fraction();
      res.rows.push_back(row);
    }
  }
  nlohmann::json basins;
  for (const char* p : {"mujoco", "linearised"}) {
    double basin = 0.0;
    for (const JointGapRow& r : res.rows) {
      if (r.plant != p) continue;
      if (!r.returned) break;
      basin = r.delta;
    }
    basins[p] = basin;
  }
  res.summary = {{"model", s.model},
                 {"joint", res.joint},
                 {"unit", res.unit},
                 {"max", max},
                 {"points", g.points},
                 {"steps", steps},
                 {"controller", "W* of the mujoco_discrete linearisation at the operating point"},
                 {"stop_rules",
                  {{"mujoco", "divergence, or fall (a mapped hinge beyond fall_angle " +
                                  Format("%g", s.fall_angle_deg) + " deg)"},
                   {"linearised", "divergence only (its trajectory's real values are kept)"}}},
                 {"operating_point", pr.backend_info["operating_point"]},
                 {"basin", basins}};
  return res;
}

void WriteJointGapOutputs(const std::string& dir, const JointGapResult& r) {
  EnsureDirectory(dir);
  std::ostringstream csv;
  csv << "delta_" << r.unit << ",plant,returned,final_rel,max_abs_dev_" << r.unit << ",limit_steps,stopped_by\n";
  for (const JointGapRow& row : r.rows)
    csv << CsvNumber(row.delta) << ',' << row.plant << ',' << (row.returned ? 1 : 0) << ',' << CsvNumber(row.final_rel)
        << ',' << CsvNumber(row.max_abs_dev) << ',' << row.limit_steps << ','
        << (row.stopped_by.empty() ? "none" : row.stopped_by) << '\n';
  WriteFileAtomic(dir + "/gap.csv", csv.str());
  WriteFileAtomic(dir + "/gap.json", r.summary.dump(2) + "\n");
}

std::string JointGapSummary(const JointGapResult& r) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "epinet gap: %s, joint %s perturbed up to %g %s; W* of MuJoCo's linearisation returns from up to\n"
                "  %g %s on MuJoCo, %g %s on the linearisation\n",
                r.summary["model"].get<std::string>().c_str(), r.joint.c_str(), r.summary["max"].get<double>(),
                r.unit.c_str(), r.summary["basin"]["mujoco"].get<double>(), r.unit.c_str(),
                r.summary["basin"]["linearised"].get<double>(), r.unit.c_str());
  return buf;
}

}  // namespace epinet
