// The operating point of a generic MJCF plant (docs/method.md §9): the pose and control about
// which Ψ = qpos − q* is measured, the model is linearised and the network's output is added to
// the control. It starts from a keyframe (MJCF's convention for a nominal pose) or qpos0 with
// zero control, and is refined to the nearest true equilibrium, qacc(q*, qvel = 0, ctrl*) = 0.
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>

#include "epinet/mujoco/model.h"

namespace epinet {

// |qacc| that counts as an equilibrium (rad/s² or m/s², every scalar degree of freedom).
constexpr double kEquilibriumTol = 1e-9;

struct OperatingPoint {
  std::string source = "qpos0";  // "qpos0" or "keyframe NAME"
  Eigen::VectorXd qpos;          // nq, the refined pose q*
  Eigen::VectorXd ctrl;          // nu, the operating control ctrl* (the keyframe's, else 0)
  Eigen::VectorXd given_qpos;    // nq, the pose before refinement
  int nv = 0;                    // the model's velocity dimension (qvel is zero there)
  double given_residual = 0.0;   // max |qacc| at the given pose
  double qacc_residual = 0.0;    // max |qacc| at q*
  int iterations = 0;            // Gauss–Newton steps taken
  double pose_change = 0.0;      // max |q* − given| over the scalar joints
  bool was_equilibrium() const { return given_residual <= kEquilibriumTol; }
};

// The starting pose: keyframe `keyframe` (its qpos and ctrl; "" = none: qpos0, zero control).
// @throws ConfigError if the model has no keyframe of that name.
OperatingPoint StartingPoint(const mjModel* m, const std::string& keyframe);

// Refines start.qpos to the nearest equilibrium at the fixed control start.ctrl: least-norm
// Gauss–Newton on r(q) = qacc(q, 0, ctrl) over the slide and hinge joints (Jacobian by central
// differences of mj_forward), backtracking on |r|, so that among the poses that zero qacc to
// first order the smallest change of pose is taken. The control is not solved for: a pose held
// by actuators (e.g. against gravity) needs its holding control in a keyframe.
// @throws ConfigError if no equilibrium is reached (max |qacc| ≤ tol) within 100 steps.
OperatingPoint FindEquilibrium(const mjModel* m, OperatingPoint start, double tol = kEquilibriumTol);

// The operating point as written to problem.json, result.json and linearize's output: source,
// qpos (q*), qvel (zero, nv entries), ctrl (ctrl*), qacc_residual, given_qpos,
// given_qacc_residual and given_is_equilibrium.
nlohmann::json OperatingPointJson(const OperatingPoint& op);

// max |qacc| over the slide/hinge dofs at (qpos, qvel = 0, ctrl).
double QaccResidual(const mjModel* m, const Eigen::VectorXd& qpos, const Eigen::VectorXd& ctrl);

}  // namespace epinet
