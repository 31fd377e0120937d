// The plant interface the learner drives (docs/method.md §1: Ω = [Ψ; ν; x], u ∈ R^n the network
// input). Implementations: LinearPlant (the paper's models) and MujocoPlant (MuJoCo physics with
// the network held in C++).
#pragma once

#include <Eigen/Dense>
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
  // The same by name (cumulative control steps): actuators whose control was clamped, and joints
  // or tendons ("tendon NAME") at a limit; only those with a positive count, in model order.
  using NamedCounts = std::vector<std::pair<std::string, long>>;
  virtual NamedCounts clamped_actuators() const { return {}; }
  virtual NamedCounts limited_joints() const { return {}; }
};

}  // namespace epinet
