// The paper's plant+network system with MuJoCo physics (docs/method.md §6): the network's units
// stay in C++ and drive MuJoCo's actuators through the readout b.
//
//   Ψ = qpos[joints] − origin,  ν = qvel[joints],  Ω = [Ψ; ν; x]
//   each control period Δt:  ctrl = clamp(b x_t) (to ctrlrange where the model limits it),
//                            N = Δt / timestep substeps of mj_step with ctrl held,
//                            x_{t+1} = x_t + Δt u_t                     (docs/method.md §1)
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <string>
#include <vector>

#include "epinet/core/closed_loop.h"
#include "epinet/mujoco/model.h"
#include "epinet/core/plant.h"
#include "epinet/core/recording.h"

namespace epinet {

class MujocoPlant final : public Plant {
 public:
  // Called after every substep with the model, the data and the network activity x that
  // drives ctrl during that substep.
  using SubstepObserver = std::function<void(const mjModel*, const mjData*, const Eigen::VectorXd& x)>;

  // b: a × n readout (a = mapping.a()); origin: the m values of qpos where Ψ = 0 (empty = the
  // model's qpos0 of the mapped joints; the point mass passes its target p_T).
  // @throws ConfigError if the timestep does not divide dt; std::invalid_argument on shapes.
  MujocoPlant(MjModelPtr model, JointMapping mapping, Eigen::MatrixXd b, double dt,
              Eigen::VectorXd origin = {});

  int state_dim() const override { return 2 * m_ + n_; }
  int input_dim() const override { return n_; }
  // mj_resetData (all other joints at qpos0, at rest), then qpos/qvel of the mapped joints and
  // x from Ω0; time restarts at 0.
  void Reset(const Eigen::VectorXd& Omega0) override;
  // One control period. If MuJoCo flags the state as unstable (bad qpos/qvel/qacc/ctrl: it
  // would silently reset the data or zero ctrl) the returned Ψ, ν are NaN, which the learner reports as diverged.
  const Eigen::VectorXd& Step(const Eigen::VectorXd& u) override;
  const Eigen::VectorXd& state() const override { return Omega_; }
  void SetLesion(const std::vector<int>& units) override;
  int actuator_dim() const override { return mapping_.a(); }
  // One control period with ctrl = F on the mapped actuators (clamped where limited; the
  // unmapped ones hold their operating control), x unchanged.
  const Eigen::VectorXd& StepActuators(const Eigen::VectorXd& F) override;
  // [time, qpos (nq), qvel (nv), act (na), qacc_warmstart (nv), ctrl (nu), Ω (n')]: what the next
  // steps depend on (the limit counts are not part of it).
  std::vector<double> SaveState() const override;
  void RestoreState(const std::vector<double>& state) override;

  // Generic MJCF plant (docs/method.md §9): every episode starts from the full pose qpos (nq)
  // instead of qpos0, and ctrl = ctrl0 + b x (ctrl0: nu entries, the operating control; the
  // unmapped actuators hold theirs). Call before the first Reset that matters.
  // @throws std::invalid_argument on sizes.
  void SetOperatingPoint(const Eigen::VectorXd& qpos, const Eigen::VectorXd& ctrl0);
  // Control steps with a clamped control / an active joint or tendon limit (cumulative), and
  // the same per mapped actuator and per joint (njnt) or tendon (ntendon).
  LimitCounts limit_counts() const override { return counts_; }
  const std::vector<long>& clamped_per_actuator() const { return clamped_per_actuator_; }
  const std::vector<long>& limit_per_joint() const { return limit_per_joint_; }
  const std::vector<long>& limit_per_tendon() const { return limit_per_tendon_; }
  NamedCounts clamped_actuators() const override;
  NamedCounts limited_joints() const override;

  void SetSubstepObserver(SubstepObserver observer) { observer_ = std::move(observer); }
  const SubstepObserver& substep_observer() const { return observer_; }

  const mjModel* model() const { return model_.get(); }
  const MjModelPtr& model_ptr() const { return model_; }
  const mjData* data() const { return data_.get(); }
  const JointMapping& mapping() const { return mapping_; }
  int substeps() const { return substeps_; }
  double dt() const { return dt_; }
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& origin() const { return origin_; }
  const std::vector<int>& lesion() const { return lesion_; }

 private:
  void ReadState();
  // The period after ctrl_ is set: clamping into d->ctrl (adding the operating control when
  // `add_operating`), the substeps and the limit counts; then Ψ, ν are read (x as it is now).
  void Simulate(bool add_operating);

  MjModelPtr model_;
  MjDataPtr data_;
  JointMapping mapping_;
  Eigen::MatrixXd b_, b_eff_;  // a × n, b_eff_ with lesioned columns zeroed
  double dt_;
  int substeps_, m_, n_;
  Eigen::VectorXd origin_, x_, x_next_, ctrl_, Omega_;
  std::vector<int> lesion_;
  SubstepObserver observer_;
  Eigen::VectorXd op_qpos_, op_ctrl_;  // empty: qpos0 and zero control
  LimitCounts counts_;
  std::vector<long> clamped_per_actuator_, limit_per_joint_, limit_per_tendon_;
  std::vector<char> joint_hit_, tendon_hit_;
};

// Records the noise-free closed loop u = W Ω from Ω0 (RunClosedLoop, core/closed_loop.h, with
// `options`): one frame at t = 0 and then one each time simulated time reaches the next multiple
// of 1/fps (frames come from the substeps, docs/method.md §7). The plant's own observer is
// restored afterwards; `result` (optional) receives how the loop ended.
// @throws std::invalid_argument if fps ≤ 0 or fps exceeds the substep rate.
RecordedEpisode RecordClosedLoop(MujocoPlant& plant, const Eigen::MatrixXd& W, const Eigen::VectorXd& Omega0,
                                 ClosedLoopOptions options, double fps, RecordedEpisode header = {},
                                 ClosedLoopResult* result = nullptr);

// Collects frames at `fps` of simulated time from any episode run on the plant (e.g. a noisy
// learning episode): attach with plant.SetSubstepObserver(recorder.Observer()) after Reset.
class EpisodeRecorder {
 public:
  // @throws std::invalid_argument if fps ≤ 0.
  EpisodeRecorder(double fps, RecordedEpisode header = {});
  // Adds the frame at the plant's current time (call after Reset, before the first Step).
  void Start(const MujocoPlant& plant);
  MujocoPlant::SubstepObserver Observer();
  const RecordedEpisode& episode() const { return episode_; }
  RecordedEpisode Take() { return std::move(episode_); }

 private:
  void Add(const mjModel* m, const mjData* d, const Eigen::VectorXd& x);
  double period_;
  long long next_ = 0;  // index of the next frame
  RecordedEpisode episode_;
};

}  // namespace epinet
