// The paper's physical parameters read out of a loaded MJCF model (docs/method.md §3, §4, §6), so
// that the paper's equations can be evaluated for any model of the same structure and compared with
// MuJoCo's own linearisation.
//
// Cart-pole structure: joint 0 a slide (the cart; M = subtree mass of its body minus the pole,
// b_f = its damping), joint 1 a hinge on a body below the cart (the pole; mp = its mass,
// l = distance of its centre of mass from the hinge axis, I = its inertia about the centre of
// mass around the hinge axis), g = |gravity|, one joint-transmission motor on the slider
// (F = gear · gain · ctrl).
// Point-mass structure: two slide joints on one body (mass = its subtree mass,
// λ_v = damping / mass), one motor on each.
#pragma once

#include <optional>
#include <string>

#include <vector>

#include "epinet/models/linear_model.h"
#include "epinet/mujoco/model.h"

namespace epinet {

// Extra dynamics the paper's equations do not have; all zero in the shipped models.
struct UnmodelledTerms {
  double max_armature = 0.0, max_frictionloss = 0.0, max_stiffness = 0.0;
  double pole_damping = 0.0;  // cart-pole: damping on the hinge
  double max_damping_mismatch = 0.0;  // point mass: |damping_x − damping_y|
  bool any() const;
  std::string Describe() const;  // "" if none
};

struct CartPoleReadout {
  CartPoleParams params;
  double force_gain = 1.0;  // ∂F/∂ctrl = gear · gain of the motor
  UnmodelledTerms unmodelled;
};

struct PointMassReadout {
  PointMassParams params;
  Eigen::Vector2d force_gain{1.0, 1.0};
  UnmodelledTerms unmodelled;
};

// The mapping has the cart-pole's joint structure (a slide then a hinge; one actuator) / the
// point mass's (two slides; two actuators).
bool HasCartPoleStructure(const mjModel* m, const JointMapping& map);
bool HasPointMassStructure(const mjModel* m, const JointMapping& map);

// @throws ConfigError if the mapping does not have the structure (naming what differs).
CartPoleReadout ReadCartPole(const mjModel* m, const JointMapping& map);
PointMassReadout ReadPointMass(const mjModel* m, const JointMapping& map);

}  // namespace epinet
