// The operating point of a generic MJCF plant (docs/method.md §9): the pose and control about
// which Ψ = qpos − q* is measured, the model is linearised and the network's output is added to
// the control. It starts from a keyframe (MJCF's convention for a nominal pose) or qpos0 with
// zero control, and is refined to the nearest true equilibrium, qacc(q*, qvel = 0, ctrl*) = 0.
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "epinet/mujoco/model.h"

namespace epinet {

// |qacc| that counts as an equilibrium (rad/s² or m/s², every scalar degree of freedom).
constexpr double kEquilibriumTol = 1e-9;

struct OperatingPoint {
  std::string source = "qpos0";  // "qpos0" or "keyframe NAME"
  Eigen::VectorXd qpos;          // nq, the refined pose q*
  Eigen::VectorXd ctrl;          // nu, the operating control ctrl* (the holding control found)
  Eigen::VectorXd given_qpos;    // nq, the pose before refinement
  Eigen::VectorXd given_ctrl;    // nu, the control before refinement (the keyframe's, else 0)
  int nv = 0;                    // the model's velocity dimension (qvel is zero there)
  double given_residual = 0.0;   // max |qacc| at the given pose
  double qacc_residual = 0.0;    // max |qacc| at q*
  int iterations = 0;            // Gauss–Newton steps taken
  double pose_change = 0.0;      // max |q* − given| over the scalar joints
  double ctrl_change = 0.0;      // max |ctrl* − given ctrl|
  bool was_equilibrium() const { return given_residual <= kEquilibriumTol; }
};

// The starting pose: keyframe `keyframe` (its qpos and ctrl; "" = none: qpos0, zero control).
// @throws ConfigError if the model has no keyframe of that name.
OperatingPoint StartingPoint(const mjModel* m, const std::string& keyframe);

// Refines the starting point to the nearest equilibrium qacc(q*, qvel = 0, ctrl*) = 0, with the
// actuators `holding` (ids) free to hold it: Gauss–Newton on r(q, c) = qacc over the slide and
// hinge dofs (Jacobians J_q, J_u by central differences of mj_forward, ctrl unclamped), each
// step a hierarchical least-norm one,
//   Δq = −(Nᵀ J_q)⁺ Nᵀ r   (N spans what J_u cannot reach: that part of r moves the pose, by the
//                          smallest change; no pose change where the actuators reach every dof),
//   Δc = −J_u⁺ (r + J_q Δq) (the least-norm change of the holding control cancels the rest),
// backtracking on |r| and at most 0.2 (rad or m) per joint and step. So gravity in any
// direction, springs and loads are held by the actuators where they reach and balanced by the
// pose where they do not; a free cart's position stays put. Actuators not in `holding` keep
// start.ctrl.  @throws ConfigError naming the violated constraint: the dof whose qacc stays above
// tol after 100 steps (and whether an actuator reaches it), a holding control outside its
// actuator's ctrlrange, or a pose outside a limited joint's range.
OperatingPoint FindEquilibrium(const mjModel* m, OperatingPoint start, const std::vector<int>& holding,
                               double tol = kEquilibriumTol);

// The geom pairs in contact at the operating point ("geom1 / geom2", MuJoCo's contact list after
// mj_forward; "#k" for an unnamed geom).
std::vector<std::string> ContactsAt(const mjModel* m, const OperatingPoint& op);

// The operating point as written to problem.json, result.json and linearize's output: source,
// qpos (q*), qvel (zero, nv entries), ctrl (ctrl*), qacc_residual, given_qpos,
// given_qacc_residual and given_is_equilibrium.
nlohmann::json OperatingPointJson(const OperatingPoint& op);

// max |qacc| over the slide/hinge dofs at (qpos, qvel = 0, ctrl).
double QaccResidual(const mjModel* m, const Eigen::VectorXd& qpos, const Eigen::VectorXd& ctrl);

}  // namespace epinet
