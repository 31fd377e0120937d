// The paper's cart-pole (docs/method.md §4): a slide and a hinge, balanced upright from a
// stabilising nominal design (the open loop is unstable).
#pragma once

#include "epinet/plants/plant_spec.h"

namespace epinet {

// Default stop-rule tolerance on the MuJoCo backend. The plant is nonlinear, so the Bellman
// regression is no longer exact: its H fluctuates from episode to episode by the nonlinear
// remainder (trained at θ0 ≤ 2°: ‖ΔH‖/‖H‖ ≈ 2e-4…2e-3 once converged, measured), and a
// tolerance below that floor only runs to max_iter.
constexpr double kMujocoTol = 1e-3;
// Discount annealing and lesion recovery on MuJoCo run through unstable closed loops; their data
// must stay in the pendulum's linear regime (at the paper's θ0 ≤ 10° a 5-step rollout of W = 0
// reaches ~40° and the regression is meaningless). Their defaults there:
constexpr double kMujocoSmallSignalTheta0Deg = 0.01;
constexpr double kMujocoSmallSignalSigma2 = 1e-6;

// Task check (docs/method.md §4): from θ0 = 5°, |θ| ≤ kCartPoleMaxAngleDeg throughout and
// |θ_T| ≤ kCartPoleFinalAngleDeg.
inline constexpr double kCartPoleTaskTheta0Deg = 5.0;
inline constexpr double kCartPoleMaxAngleDeg = 10.0;
inline constexpr double kCartPoleFinalAngleDeg = 0.5;

// The default start (docs/method.md §4): the discounted-LQR gain of the nominal model
// NominalCartPole(params) with the true readout b.
Eigen::MatrixXd NominalCartPoleW0(const Settings& s, const Eigen::MatrixXd& b);

const PlantSpec& CartPolePlant();

}  // namespace epinet
