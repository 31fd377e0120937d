// The MuJoCo backend of `epinet learn` (docs/method.md §6): the learner drives a MujocoPlant, W* is
// the optimum of MuJoCo's own discrete linearisation of one control period (with the network
// appended as in docs/method.md §1), and the paper's model is what the plant's spec makes of the
// MJCF (its equations with the read-out physics, or the model's own linearisation).
#pragma once

#include <memory>

#include "epinet/backends/backend.h"
#include "epinet/mujoco/linearize.h"
#include "epinet/mujoco/model.h"
#include "epinet/mujoco/plant.h"
#include "epinet/plants/plant_spec.h"

namespace epinet {

class MujocoBackend final : public PlantBackend {
 public:
  // Loads settings.model (default: the plant's shipped model), maps the joints and actuators as
  // the plant requires, finds its operating point and linearises the model there.
  // @throws ConfigError for a missing/rejected model, a bad mapping, or a timestep that does
  //         not divide dt — before any learning starts.
  explicit MujocoBackend(const Settings& resolved);

  // reference = MuJoCo's discrete map ("mujoco_discrete"); paper = the plant's (PrepareMujoco);
  // backend_info; W0 rebuilt.
  void Prepare(Problem& problem) const override;
  std::unique_ptr<Plant> MakePlant(const Problem& problem) const override;
  // The plant's fall rule (PlantSpec::Fell).
  std::function<bool(const Eigen::VectorXd&)> FellPredicate(const Problem& problem) const override;

  std::unique_ptr<MujocoPlant> MakeMujocoPlant(const Problem& problem) const;
  const MjModelPtr& model() const { return model_; }
  const JointMapping& mapping() const { return info_.map; }
  const MujocoLinearization& linearization() const { return info_.lin; }
  const std::string& model_path() const { return info_.path; }
  // The operating point: the generic plant's refined equilibrium (docs/method.md §9); the paper
  // plants' qpos0 and zero control.
  const OperatingPoint& operating_point() const { return info_.op; }
  // Everything above, as the plant specs take it.
  const MujocoModelInfo& info() const { return info_; }

 private:
  const PlantSpec* spec_;
  MjModelPtr model_;
  MujocoModelInfo info_;
};

}  // namespace epinet
