#include "epinet/backends/mujoco_backend.h"

#include <algorithm>
#include <cmath>

#include "epinet/core/io.h"
#include "epinet/core/math.h"
#include "epinet/known_model/lqr.h"
#include "epinet/mujoco/physics.h"

namespace epinet {

Settings ResolveSettings(Config c, const ResolveOptions& options) {
  if (c.plant == PlantKind::kMjcf && !c.model.empty()) {
    const MjModelPtr model = LoadMujocoModel(c.model);
    const JointMapping map = ResolveMapping(model.get(), c.joints, c.actuators);
    c.joint_count = map.m();
    c.actuator_count = map.a();
    c.joint_is_hinge.clear();
    for (int j : map.joints) c.joint_is_hinge.push_back(model->jnt_type[j] == mjJNT_HINGE);
  }
  return Resolve(c, options);
}

namespace {

// Both plant kinds compute W* for the map MuJoCo steps and record its linearisation.
void UseMujocoReference(const MujocoLinearization& lin, Problem& pr, json& info) {
  pr.reference = lin.mujoco;
  pr.reference_name = "mujoco_discrete";
  info["A_c"] = MatrixToJson(lin.continuous.Ac);
  info["B_c"] = MatrixToJson(lin.continuous.Bc);
  info["A_d_mujoco"] = MatrixToJson(lin.mujoco.Ad);
  info["B_d_mujoco"] = MatrixToJson(lin.mujoco.Bd);
  info["rho_A_d_mujoco"] = SpectralRadius(lin.mujoco.Ad);
}

}  // namespace

MujocoBackend::MujocoBackend(const Settings& s)
    : path_(s.model.empty() ? DefaultModelPath(s.plant) : s.model), plant_(s.plant) {
  model_ = LoadMujocoModel(path_);
  if (plant_ == PlantKind::kMjcf) {
    map_ = ResolveMapping(model_.get(), s.joints, s.actuators);
    if (map_.m() != s.m() || map_.a() != s.actuator_count)
      throw ConfigError("the settings were resolved for another mapping of " + path_);
    op_ = FindEquilibrium(model_.get(), StartingPoint(model_.get(), s.keyframe));
    lin_ = Linearize(model_.get(), map_, s.dt, kLinearizeEps, &op_);
    return;
  }
  map_ = ResolveMapping(model_.get(), s.joints, s.actuators, s.m(), s.plant == PlantKind::kCartPole ? 1 : 2);
  if (s.plant != PlantKind::kMjcf) CheckPlantJoints(model_.get(), map_, s.plant);
  op_ = StartingPoint(model_.get(), "");
  lin_ = Linearize(model_.get(), map_, s.dt);
}

void MujocoBackend::Prepare(Problem& pr) const {
  Settings& s = pr.settings;
  const mjModel* m = model_.get();
  if (plant_ == PlantKind::kMjcf) {
    // The generic plant (docs/method.md §9): its "paper" model is forward Euler of this model's
    // own linearisation at the operating point; W* is for MuJoCo's discrete linearisation.
    json info;
    info["model"] = path_;
    info["joints"] = map_.joint_names;
    info["actuators"] = map_.actuator_names;
    info["timestep"] = m->opt.timestep;
    info["substeps"] = lin_.substeps;
    info["operating_point"] = OperatingPointJson(op_);
    std::vector<std::string> unmapped;
    for (int j = 0; j < m->njnt; ++j)
      if (std::find(map_.joints.begin(), map_.joints.end(), j) == map_.joints.end())
        unmapped.push_back(MujocoName(m, mjOBJ_JOINT, j));
    info["unmapped_joints"] = unmapped;
    pr.continuous = lin_.continuous;
    pr.paper = lin_.euler;
    UseMujocoReference(lin_, pr, info);
    info["rho_A_d_euler"] = SpectralRadius(pr.paper.Ad);
    pr.backend_info = info;
    BuildInitialPolicy(pr);
    return;
  }
  const std::optional<PlantKind> structure = DetectStructure(m, map_);
  json info;
  info["model"] = path_;
  info["joints"] = map_.joint_names;
  info["actuators"] = map_.actuator_names;
  info["timestep"] = m->opt.timestep;
  info["substeps"] = lin_.substeps;
  bool paper_from_model = false;
  if (structure == plant_) {
    try {
      pr.continuous = PaperContinuousFromModel(m, map_, plant_);
      if (plant_ == PlantKind::kCartPole) {
        const CartPoleReadout r = ReadCartPole(m, map_);
        s.cartpole = r.params;
        info["force_gain"] = r.force_gain;
        info["unmodelled"] = r.unmodelled.Describe();
      } else {
        const PointMassReadout r = ReadPointMass(m, map_);
        s.pointmass = r.params;
        info["force_gain"] = {r.force_gain(0), r.force_gain(1)};
        info["unmodelled"] = r.unmodelled.Describe();
      }
      paper_from_model = true;
    } catch (const ConfigError& e) {
      info["unmodelled"] = std::string("not the paper's structure: ") + e.what();
    }
  }
  info["paper_physics_from"] = paper_from_model ? "model" : "config";
  pr.paper = DiscretizeEuler(pr.continuous, s.dt);
  UseMujocoReference(lin_, pr, info);
  info["rho_A_d_paper"] = SpectralRadius(pr.paper.Ad);
  info["rel_diff_paper_vs_mujoco"] = RelativeDifference(pr.paper, lin_.mujoco);
  pr.backend_info = info;
  BuildInitialPolicy(pr);
}

std::unique_ptr<MujocoPlant> MujocoBackend::MakeMujocoPlant(const Problem& pr) const {
  Eigen::VectorXd origin(map_.m());
  if (plant_ == PlantKind::kMjcf) {
    for (int i = 0; i < map_.m(); ++i) origin(i) = op_.qpos(map_.qpos_adr[i]);
    auto plant = std::make_unique<MujocoPlant>(model_, map_, pr.b, pr.settings.dt, origin);
    plant->SetOperatingPoint(op_.qpos, op_.ctrl);
    plant->Reset(Eigen::VectorXd::Zero(plant->state_dim()));
    return plant;
  }
  for (int i = 0; i < map_.m(); ++i) origin(i) = model_->qpos0[map_.qpos_adr[i]];
  if (pr.settings.plant == PlantKind::kPointMass) origin += pr.settings.target;  // Ψ = p − p_T
  return std::make_unique<MujocoPlant>(model_, map_, pr.b, pr.settings.dt, origin);
}

std::unique_ptr<Plant> MujocoBackend::MakePlant(const Problem& pr) const { return MakeMujocoPlant(pr); }

std::function<bool(const Eigen::VectorXd&)> MujocoBackend::FellPredicate(const Problem& pr) const {
  if (pr.settings.plant == PlantKind::kMjcf) {  // any mapped hinge past fall_angle
    std::vector<int> hinges;
    for (int i = 0; i < pr.settings.m(); ++i)
      if (pr.settings.joint_is_hinge[i]) hinges.push_back(i);
    if (hinges.empty()) return {};
    const double limit = pr.settings.fall_angle_deg * kDeg;
    return [limit, hinges](const Eigen::VectorXd& Omega) {
      for (int i : hinges)
        if (std::abs(Omega(i)) > limit) return true;
      return false;
    };
  }
  if (pr.settings.plant != PlantKind::kCartPole) return {};
  const double limit = pr.settings.fall_angle_deg * kDeg;
  return [limit](const Eigen::VectorXd& Omega) { return std::abs(Omega(1)) > limit; };
}

}  // namespace epinet
