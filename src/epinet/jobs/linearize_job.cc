#include "epinet/jobs/linearize_job.h"

#include <cstdio>
#include <sstream>

#include "epinet/plants/registry.h"
#include "epinet/core/io.h"
#include "epinet/known_model/lqr.h"

namespace epinet {

LinearizeReport RunLinearize(const std::string& model_path, const std::vector<std::string>& joints,
                             const std::vector<std::string>& actuators, double dt, double eps,
                             const std::string& keyframe) {
  if (!(dt > 0)) throw ConfigError("--dt must be positive");
  if (!(eps > 0)) throw ConfigError("--eps must be positive");
  LinearizeReport r;
  r.model_path = model_path;
  const MjModelPtr model = LoadMujocoModel(model_path);
  const mjModel* m = model.get();
  r.map = ResolveMapping(m, joints, actuators);
  r.timestep = m->opt.timestep;
  r.op = FindEquilibrium(m, StartingPoint(m, keyframe), r.map.actuators);
  r.L = Linearize(m, r.map, dt, eps, &r.op);
  // The paper's equations, for the first plant whose structure the mapping has.
  try {
    for (const PlantSpec* p : Plants()) {
      const std::optional<PaperModelReadout> paper = p->ReadPaperModel(m, r.map, &r.L.continuous);
      if (!paper) continue;
      r.structure = p->name();
      r.readout = paper->parameters;
      r.readout["force_gain"] = paper->force_gain;
      r.unmodelled = paper->unmodelled;
      r.paper_continuous = paper->continuous;
      r.hinge_sign = paper->hinge_sign;
      r.input_sign = paper->input_sign;
      break;
    }
  } catch (const ConfigError& e) {
    // Joint types fit, the rest does not (e.g. a pole of several bodies): no paper side.
    r.unmodelled = std::string("not the paper's structure: ") + e.what();
    r.structure.clear();
    r.readout = nullptr;
  }
  return r;
}

namespace {

double MaxAbs(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).cwiseAbs().maxCoeff(); }

}  // namespace

nlohmann::json LinearizeReportJson(const LinearizeReport& r) {
  const MujocoLinearization& L = r.L;
  nlohmann::json j;
  j["model"] = r.model_path;
  j["structure"] = r.structure.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.structure);
  j["joints"] = r.map.joint_names;
  j["actuators"] = r.map.actuator_names;
  j["state"] = "[qpos - q*; qvel] of the joints; input = ctrl - ctrl* of the actuators";
  j["reference"] = r.op.source + " refined to the nearest equilibrium (q*, zero velocity, ctrl*)";
  j["operating_point"] = OperatingPointJson(r.op);
  j["dt"] = L.dt;
  j["timestep"] = r.timestep;
  j["substeps"] = L.substeps;
  j["eps"] = L.eps;
  j["A_c"] = MatrixToJson(L.continuous.Ac);
  j["B_c"] = MatrixToJson(L.continuous.Bc);
  j["A_d_mujoco"] = MatrixToJson(L.mujoco.Ad);
  j["B_d_mujoco"] = MatrixToJson(L.mujoco.Bd);
  j["A_d_zoh"] = MatrixToJson(L.zoh.Ad);
  j["B_d_zoh"] = MatrixToJson(L.zoh.Bd);
  j["A_d_euler"] = MatrixToJson(L.euler.Ad);
  j["B_d_euler"] = MatrixToJson(L.euler.Bd);
  j["rho"] = {{"A_d_mujoco", SpectralRadius(L.mujoco.Ad)},
              {"A_d_zoh", SpectralRadius(L.zoh.Ad)},
              {"A_d_euler", SpectralRadius(L.euler.Ad)}};
  // ‖X − Y‖_F / ‖Y‖_F of the stacked [A_d B_d].
  j["rel_diff"] = {{"mujoco_vs_zoh", RelativeDifference(L.mujoco, L.zoh)},
                   {"euler_vs_zoh", RelativeDifference(L.euler, L.zoh)},
                   {"euler_vs_mujoco", RelativeDifference(L.euler, L.mujoco)}};
  if (r.paper_continuous) {
    const ContinuousPlant& p = *r.paper_continuous;
    const DiscretePlant pe = DiscretizeEuler(p, L.dt);
    nlohmann::json paper;
    paper["parameters"] = r.readout;
    paper["sign_convention"] = {{"hinge", r.hinge_sign}, {"input", r.input_sign}};
    paper["A_c"] = MatrixToJson(p.Ac);
    paper["B_c"] = MatrixToJson(p.Bc);
    paper["A_d_euler"] = MatrixToJson(pe.Ad);
    paper["B_d_euler"] = MatrixToJson(pe.Bd);
    paper["max_abs_diff_A_c"] = MaxAbs(L.continuous.Ac, p.Ac);
    paper["max_abs_diff_B_c"] = MaxAbs(L.continuous.Bc, p.Bc);
    paper["rel_diff_euler_vs_mujoco"] = RelativeDifference(pe, L.mujoco);
    paper["rel_diff_euler_vs_zoh"] = RelativeDifference(pe, L.zoh);
    j["paper"] = paper;
  }
  j["unmodelled"] = r.unmodelled;
  return j;
}

std::string LinearizeReportTable(const LinearizeReport& r) {
  const MujocoLinearization& L = r.L;
  std::ostringstream o;
  char buf[512];
  auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  };
  o << "epinet linearize: " << r.model_path << " ("
    << (r.structure.empty() ? "no paper structure recognised" : r.structure + " structure") << ")\n";
  o << "  joints " << join(r.map.joint_names) << "; actuators " << join(r.map.actuator_names) << "\n";
  std::snprintf(buf, sizeof buf, "  dt = %g s = %d substeps of %g s; central differences, eps = %g\n", L.dt,
                L.substeps, r.timestep, L.eps);
  o << buf;
  std::string q;
  for (int i = 0; i < r.op.qpos.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.9g", i ? ", " : "", r.op.qpos(i));
    q += buf;
  }
  std::string c;
  for (int i = 0; i < r.op.ctrl.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.9g", i ? ", " : "", r.op.ctrl(i));
    c += buf;
  }
  std::snprintf(buf, sizeof buf, "  operating point (%s): qpos = [%s], qvel = 0, ctrl = [%s], max |qacc| = %.2e\n",
                r.op.source.c_str(), q.c_str(), c.c_str(), r.op.qacc_residual);
  o << buf;
  if (!r.op.was_equilibrium()) {
    std::snprintf(buf, sizeof buf,
                  "  WARNING: the given pose (%s) is not an equilibrium (max |qacc| = %.3g); linearised about the "
                  "nearest one instead (max pose change %.3g, max holding control change %.3g)\n",
                  r.op.source.c_str(), r.op.given_residual, r.op.pose_change, r.op.ctrl_change);
    o << buf;
  }
  if (r.paper_continuous) {
    std::string params;
    for (const auto& [k, v] : r.readout.items()) {
      std::string val;
      for (const auto& x : v.is_array() ? v : nlohmann::json::array({v})) {
        char num[32];
        std::snprintf(num, sizeof num, "%.10g", x.get<double>());
        val += (val.empty() ? "" : ",") + std::string(num);
      }
      params += (params.empty() ? "" : " ") + k + "=" + val;
    }
    o << "  read out of the model: " << params << "\n";
    std::snprintf(buf, sizeof buf, "  continuous parity with the paper's equations: max|dA_c| = %.2e, max|dB_c| = %.2e\n",
                  MaxAbs(L.continuous.Ac, r.paper_continuous->Ac), MaxAbs(L.continuous.Bc, r.paper_continuous->Bc));
    o << buf;
    if (r.hinge_sign < 0 || r.input_sign < 0)
      o << "  sign convention: compared with " << (r.hinge_sign < 0 ? "theta -> -theta (the hinge axis points the other way)" : "")
        << (r.hinge_sign < 0 && r.input_sign < 0 ? " and " : "")
        << (r.input_sign < 0 ? "ctrl -> -ctrl (the force acts the other way)" : "") << "; the physics agrees\n";
  }
  if (!r.unmodelled.empty()) o << "  note: " << r.unmodelled << "\n";
  o << "  (forward Euler of this model's linearisation; for the paper's plants it is the paper's discretisation)\n";
  o << "  discrete map of one period     rho(A_d)    |X-Y|_F/|Y|_F of [A_d B_d]:  vs ZOH     vs MuJoCo\n";
  std::snprintf(buf, sizeof buf, "    MuJoCo (%3d substeps)       %10.6f                                %9.3e   -\n",
                L.substeps, SpectralRadius(L.mujoco.Ad), RelativeDifference(L.mujoco, L.zoh));
  o << buf;
  std::snprintf(buf, sizeof buf, "    ZOH (matrix exponential)    %10.6f                                -           %9.3e\n",
                SpectralRadius(L.zoh.Ad), RelativeDifference(L.zoh, L.mujoco));
  o << buf;
  std::snprintf(buf, sizeof buf, "    forward Euler of A_c, B_c   %10.6f                                %9.3e   %9.3e\n",
                SpectralRadius(L.euler.Ad), RelativeDifference(L.euler, L.zoh), RelativeDifference(L.euler, L.mujoco));
  o << buf;
  return o.str();
}

}  // namespace epinet
