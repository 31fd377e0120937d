#include "epinet/backends/mujoco_backend.h"

#include <cmath>

#include "epinet/core/io.h"
#include "epinet/core/math.h"
#include "epinet/known_model/lqr.h"
#include "epinet/mujoco/physics.h"

namespace epinet {

MujocoBackend::MujocoBackend(const Settings& s)
    : path_(s.model.empty() ? DefaultModelPath(s.plant) : s.model), plant_(s.plant) {
  model_ = LoadMujocoModel(path_);
  map_ = ResolveMapping(model_.get(), s.joints, s.actuators, s.m(), s.plant == PlantKind::kCartPole ? 1 : 2);
  CheckPlantJoints(model_.get(), map_, s.plant);
  lin_ = Linearize(model_.get(), map_, s.dt);
}

void MujocoBackend::Prepare(Problem& pr) const {
  Settings& s = pr.settings;
  const mjModel* m = model_.get();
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
  pr.reference = lin_.mujoco;
  pr.reference_name = "mujoco_discrete";
  info["A_c"] = MatrixToJson(lin_.continuous.Ac);
  info["B_c"] = MatrixToJson(lin_.continuous.Bc);
  info["A_d_mujoco"] = MatrixToJson(lin_.mujoco.Ad);
  info["B_d_mujoco"] = MatrixToJson(lin_.mujoco.Bd);
  info["rho_A_d_mujoco"] = SpectralRadius(lin_.mujoco.Ad);
  info["rho_A_d_paper"] = SpectralRadius(pr.paper.Ad);
  info["rel_diff_paper_vs_mujoco"] = RelativeDifference(pr.paper, lin_.mujoco);
  pr.backend_info = info;
  BuildInitialPolicy(pr);
}

std::unique_ptr<MujocoPlant> MujocoBackend::MakeMujocoPlant(const Problem& pr) const {
  Eigen::VectorXd origin(map_.m());
  for (int i = 0; i < map_.m(); ++i) origin(i) = model_->qpos0[map_.qpos_adr[i]];
  if (pr.settings.plant == PlantKind::kPointMass) origin += pr.settings.target;  // Ψ = p − p_T
  return std::make_unique<MujocoPlant>(model_, map_, pr.b, pr.settings.dt, origin);
}

std::unique_ptr<Plant> MujocoBackend::MakePlant(const Problem& pr) const { return MakeMujocoPlant(pr); }

std::function<bool(const Eigen::VectorXd&)> MujocoBackend::FellPredicate(const Problem& pr) const {
  if (pr.settings.plant != PlantKind::kCartPole) return {};
  const double limit = pr.settings.fall_angle_deg * kDeg;
  return [limit](const Eigen::VectorXd& Omega) { return std::abs(Omega(1)) > limit; };
}

}  // namespace epinet
