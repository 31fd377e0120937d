#include "epinet/mujoco/physics.h"

#include <cmath>
#include <sstream>

#include "epinet/core/error.h"

namespace epinet {
namespace {

bool IsSlide(const mjModel* m, int j) { return m->jnt_type[j] == mjJNT_SLIDE; }
bool IsHinge(const mjModel* m, int j) { return m->jnt_type[j] == mjJNT_HINGE; }

bool IsDescendant(const mjModel* m, int body, int ancestor) {
  for (int b = body; b > 0; b = m->body_parentid[b])
    if (b == ancestor) return true;
  return ancestor == 0;
}

// Force per unit ctrl of a motor-like actuator on joint j; ConfigError if it is not one.
double MotorGain(const mjModel* m, int act, int joint) {
  const std::string name = MujocoName(m, mjOBJ_ACTUATOR, act);
  if ((m->actuator_trntype[act] != mjTRN_JOINT && m->actuator_trntype[act] != mjTRN_JOINTINPARENT) ||
      m->actuator_trnid[2 * act] != joint)
    throw ConfigError("actuator \"" + name + "\" does not drive joint \"" + MujocoName(m, mjOBJ_JOINT, joint) +
                      "\" through a joint transmission of its own (the paper's equations need one motor per "
                      "coordinate; MuJoCo's linearisation covers any transmission)");
  if (m->actuator_dyntype[act] != mjDYN_NONE || m->actuator_gaintype[act] != mjGAIN_FIXED ||
      m->actuator_biastype[act] != mjBIAS_NONE)
    throw ConfigError("actuator \"" + name + "\" is not a plain motor (no dynamics, fixed gain, no bias)");
  return m->actuator_gear[6 * act] * m->actuator_gainprm[mjNGAIN * act];
}

void AddJointTerms(const mjModel* m, int j, UnmodelledTerms& u) {
  const int dof = m->jnt_dofadr[j];
  u.max_armature = std::max(u.max_armature, std::abs(m->dof_armature[dof]));
  u.max_frictionloss = std::max(u.max_frictionloss, std::abs(m->dof_frictionloss[dof]));
  u.max_stiffness = std::max(u.max_stiffness, std::abs(m->jnt_stiffness[j]));
}

double GravityNorm(const mjModel* m) {
  return std::sqrt(m->opt.gravity[0] * m->opt.gravity[0] + m->opt.gravity[1] * m->opt.gravity[1] +
                   m->opt.gravity[2] * m->opt.gravity[2]);
}

}  // namespace

bool UnmodelledTerms::any() const { return !Describe().empty(); }

std::string UnmodelledTerms::Describe() const {
  std::ostringstream o;
  auto add = [&](const char* what, double v) {
    if (v != 0.0) o << (o.tellp() > 0 ? ", " : "") << what << " " << v;
  };
  add("armature", max_armature);
  add("frictionloss", max_frictionloss);
  add("stiffness", max_stiffness);
  add("hinge damping", pole_damping);
  add("damping mismatch", max_damping_mismatch);
  return o.str();
}

bool HasCartPoleStructure(const mjModel* m, const JointMapping& map) {
  return map.m() == 2 && map.a() == 1 && IsSlide(m, map.joints[0]) && IsHinge(m, map.joints[1]);
}

bool HasPointMassStructure(const mjModel* m, const JointMapping& map) {
  return map.m() == 2 && map.a() == 2 && IsSlide(m, map.joints[0]) && IsSlide(m, map.joints[1]);
}

CartPoleReadout ReadCartPole(const mjModel* m, const JointMapping& map) {
  if (!HasCartPoleStructure(m, map))
    throw ConfigError("the mapped joints/actuators do not have the cart-pole structure (slide, hinge; one actuator)");
  const int js = map.joints[0], jh = map.joints[1];
  const int cart = m->jnt_bodyid[js], pole = m->jnt_bodyid[jh];
  if (pole == cart || !IsDescendant(m, pole, cart))
    throw ConfigError("the hinge's body must hang below the slider's body");
  if (m->body_subtreemass[pole] != m->body_mass[pole])
    throw ConfigError("the pole must be a single body (its subtree has more mass than the body)");
  CartPoleReadout r;
  CartPoleParams& p = r.params;
  p.mp = m->body_mass[pole];
  p.M = m->body_subtreemass[cart] - p.mp;
  // Centre of mass relative to the hinge, perpendicular to the axis (pole body frame).
  const mjtNum* axis = m->jnt_axis + 3 * jh;
  mjtNum rel[3];
  for (int i = 0; i < 3; ++i) rel[i] = m->body_ipos[3 * pole + i] - m->jnt_pos[3 * jh + i];
  const double along = rel[0] * axis[0] + rel[1] * axis[1] + rel[2] * axis[2];
  double l2 = 0.0;
  for (int i = 0; i < 3; ++i) l2 += (rel[i] - along * axis[i]) * (rel[i] - along * axis[i]);
  p.l = std::sqrt(l2);
  // Inertia about the hinge axis: the axis in the principal frame, I = Σ_k I_k a_k².
  mjtNum axis_inertial[3], qinv[4];
  mju_negQuat(qinv, m->body_iquat + 4 * pole);
  mju_rotVecQuat(axis_inertial, axis, qinv);
  p.I = 0.0;
  for (int k = 0; k < 3; ++k) p.I += m->body_inertia[3 * pole + k] * axis_inertial[k] * axis_inertial[k];
  p.bf = m->dof_damping[m->jnt_dofadr[js]];
  p.g = GravityNorm(m);
  r.force_gain = MotorGain(m, map.actuators[0], js);
  AddJointTerms(m, js, r.unmodelled);
  AddJointTerms(m, jh, r.unmodelled);
  r.unmodelled.pole_damping = m->dof_damping[m->jnt_dofadr[jh]];
  return r;
}

PointMassReadout ReadPointMass(const mjModel* m, const JointMapping& map) {
  if (!HasPointMassStructure(m, map))
    throw ConfigError("the mapped joints/actuators do not have the point-mass structure (two slides; two actuators)");
  const int jx = map.joints[0], jy = map.joints[1];
  const int body = m->jnt_bodyid[jx];
  if (m->jnt_bodyid[jy] != body) throw ConfigError("the point mass's two slide joints must be on one body");
  PointMassReadout r;
  r.params.mass = m->body_subtreemass[body];
  const double dx = m->dof_damping[m->jnt_dofadr[jx]], dy = m->dof_damping[m->jnt_dofadr[jy]];
  r.params.lambda_v = dx / r.params.mass;
  r.unmodelled.max_damping_mismatch = std::abs(dx - dy);
  r.force_gain = {MotorGain(m, map.actuators[0], jx), MotorGain(m, map.actuators[1], jy)};
  AddJointTerms(m, jx, r.unmodelled);
  AddJointTerms(m, jy, r.unmodelled);
  return r;
}

}  // namespace epinet
