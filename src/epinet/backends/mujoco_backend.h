// The MuJoCo backend of `epinet learn` (docs/method.md §6): the learner drives a MujocoPlant, W* is
// the optimum of MuJoCo's own discrete linearisation of one control period (with the network
// appended as in docs/method.md §1), and the paper's Euler model is evaluated from the physical
// parameters read out of the MJCF.
#pragma once

#include <memory>

#include "epinet/backends/backend.h"
#include "epinet/mujoco/linearize.h"
#include "epinet/mujoco/model.h"
#include "epinet/mujoco/plant.h"

namespace epinet {

class MujocoBackend final : public PlantBackend {
 public:
  // Loads settings.model (default models/<plant>.xml), maps settings.joints/actuators (m = 2
  // joints; 1 actuator for the cart-pole, 2 for the point mass; any for "mjcf", which also finds
  // its operating point) and linearises the model.
  // @throws ConfigError for a missing/rejected model, a bad mapping, or a timestep that does
  //         not divide dt — before any learning starts.
  explicit MujocoBackend(const Settings& resolved);

  // reference = MuJoCo's discrete map ("mujoco_discrete"); paper = Euler of the paper's
  // equations with the read-out physics (also written into settings.physics), or of the
  // config's physics when the model does not have the plant's structure; W0 rebuilt.
  void Prepare(Problem& problem) const override;
  std::unique_ptr<Plant> MakePlant(const Problem& problem) const override;
  // Cart-pole: |θ| > fall_angle. Point mass: none.
  std::function<bool(const Eigen::VectorXd&)> FellPredicate(const Problem& problem) const override;

  std::unique_ptr<MujocoPlant> MakeMujocoPlant(const Problem& problem) const;
  const MjModelPtr& model() const { return model_; }
  const JointMapping& mapping() const { return map_; }
  const MujocoLinearization& linearization() const { return lin_; }
  const std::string& model_path() const { return path_; }
  // Plant "mjcf": the refined operating point (docs/method.md §9); presets: qpos0, zero control.
  const OperatingPoint& operating_point() const { return op_; }

 private:
  std::string path_;
  PlantKind plant_;
  MjModelPtr model_;
  JointMapping map_;
  OperatingPoint op_;
  MujocoLinearization lin_;
};

// Resolve (settings.h) for every plant; for "mjcf" it first loads the model to count the mapped
// joints and actuators and their types, which the defaults and checks depend on.
// @throws ConfigError as Resolve, LoadMujocoModel and ResolveMapping do.
Settings ResolveSettings(Config config, const ResolveOptions& options = {});

}  // namespace epinet
