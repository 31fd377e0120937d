// The plant interface the learner drives (docs/method.md §1: Ω = [Ψ; ν; x], u ∈ R^n the network
// input). Implementations: LinearPlant (the paper's models) and MujocoPlant (MuJoCo physics with
// the network held in C++).
#pragma once

#include <Eigen/Dense>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace epinet {

// Control steps at a limit of the model since the plant was made (cumulative): a control
// clamped to its range, a joint or tendon at its limit. The linear plants have none.
struct LimitCounts {
  long ctrl_clamped = 0;  // steps with at least one control clamped
  long joint_limit = 0;   // steps with at least one joint/tendon limit active
};

class Plant {
 public:
  virtual ~Plant() = default;
  virtual int state_dim() const = 0;  // n' = 2m + n
  virtual int input_dim() const = 0;  // n
  // Start an episode from Ω0.  @throws std::invalid_argument on a wrong size.
  virtual void Reset(const Eigen::VectorXd& Omega0) = 0;
  // Advance one control period with network input u; returns Ω_{t+1}.
  virtual const Eigen::VectorXd& Step(const Eigen::VectorXd& u) = 0;
  virtual const Eigen::VectorXd& state() const = 0;
  // Zero the listed columns of the readout b (paper §III-C); an empty list restores the
  // intact network.  @throws std::invalid_argument for an index outside [0, n).
  virtual void SetLesion(const std::vector<int>& units) = 0;
  virtual LimitCounts limit_counts() const { return {}; }
  // ---- for environments that drive the plant directly (the Python module's Env) -------------
  // Number of actuator inputs F (the rows of the readout b).
  virtual int actuator_dim() const { return 0; }
  // One control period with the actuator input F (actuator_dim() values) held in place of the
  // readout's b x_t; the network state x is unchanged. MuJoCo: F is the mapped actuators' ctrl
  // itself (clamped to ctrlrange where limited), not a change from the operating control.
  // @throws std::invalid_argument on a wrong size; std::logic_error where a plant has no such input.
  virtual const Eigen::VectorXd& StepActuators(const Eigen::VectorXd& F) {
    (void)F;
    throw std::logic_error("this plant cannot be driven by its actuators directly");
  }
  // The complete simulation state as numbers (for copies of a plant: a plant made from the same
  // settings and given this state continues bit for bit as the original would).
  // The default (the state Ω) suits a plant whose Ω is its whole state.
  virtual std::vector<double> SaveState() const { return {state().data(), state().data() + state().size()}; }
  // @throws std::invalid_argument if `state` is not a SaveState() of a plant of this shape;
  // std::logic_error where a plant cannot restore one.
  virtual void RestoreState(const std::vector<double>& state) {
    (void)state;
    throw std::logic_error("this plant cannot restore a saved state");
  }
  // The same by name (cumulative control steps): actuators whose control was clamped, and joints
  // or tendons ("tendon NAME") at a limit; only those with a positive count, in model order.
  using NamedCounts = std::vector<std::pair<std::string, long>>;
  virtual NamedCounts clamped_actuators() const { return {}; }
  virtual NamedCounts limited_joints() const { return {}; }
};

}  // namespace epinet
