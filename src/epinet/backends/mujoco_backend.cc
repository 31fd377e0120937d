#include "epinet/backends/mujoco_backend.h"

#include "epinet/core/io.h"
#include "epinet/known_model/lqr.h"
#include "epinet/plants/registry.h"

namespace epinet {

MujocoBackend::MujocoBackend(const Settings& s) : spec_(&PlantOf(s)) {
  info_.path = s.model.empty() ? spec_->DefaultModelPath() : s.model;
  if (info_.path.empty()) throw ConfigError(std::string("plant \"") + spec_->name() + "\" needs a model");
  model_ = LoadMujocoModel(info_.path);
  info_.model = model_.get();
  info_.map = spec_->MapModel(model_.get(), s);
  info_.op = spec_->OperatingPointOf(model_.get(), s);
  info_.lin = spec_->holds_operating_point() ? Linearize(model_.get(), info_.map, s.dt, kLinearizeEps, &info_.op)
                                             : Linearize(model_.get(), info_.map, s.dt);
}

void MujocoBackend::Prepare(Problem& pr) const {
  const mjModel* m = model_.get();
  json info;
  info["model"] = info_.path;
  info["joints"] = info_.map.joint_names;
  info["actuators"] = info_.map.actuator_names;
  info["timestep"] = m->opt.timestep;
  info["substeps"] = info_.lin.substeps;
  spec_->PrepareMujoco(pr, info_, info);
  // W* is computed for the map MuJoCo steps; its linearisation is recorded.
  const MujocoLinearization& lin = info_.lin;
  pr.reference = lin.mujoco;
  pr.reference_name = "mujoco_discrete";
  info["A_c"] = MatrixToJson(lin.continuous.Ac);
  info["B_c"] = MatrixToJson(lin.continuous.Bc);
  info["A_d_mujoco"] = MatrixToJson(lin.mujoco.Ad);
  info["B_d_mujoco"] = MatrixToJson(lin.mujoco.Bd);
  info["rho_A_d_mujoco"] = SpectralRadius(lin.mujoco.Ad);
  pr.backend_info = info;
  BuildInitialPolicy(pr);
}

std::unique_ptr<MujocoPlant> MujocoBackend::MakeMujocoPlant(const Problem& pr) const {
  auto plant = std::make_unique<MujocoPlant>(model_, info_.map, pr.b, pr.settings.dt, spec_->Origin(pr, info_));
  if (spec_->holds_operating_point()) {
    plant->SetOperatingPoint(info_.op.qpos, info_.op.ctrl);
    plant->Reset(Eigen::VectorXd::Zero(plant->state_dim()));
  }
  return plant;
}

std::unique_ptr<Plant> MujocoBackend::MakePlant(const Problem& pr) const { return MakeMujocoPlant(pr); }

std::function<bool(const Eigen::VectorXd&)> MujocoBackend::FellPredicate(const Problem& pr) const {
  return spec_->Fell(pr.settings);
}

}  // namespace epinet
