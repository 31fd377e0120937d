// The generic MJCF plant (docs/method.md §9): any model's slide and hinge joints about an
// operating point, on MuJoCo only, learned by discount annealing from W0 = 0 with small-signal
// data by default.
#pragma once

#include "epinet/plants/plant_spec.h"

namespace epinet {

// Defaults per mapped joint type: the half-width of the initial pose spread (rad for a hinge, m
// for a slide) and the exploration variance are small-signal, so that the data stay in the
// model's linear regime and off its limits: at a generic operating point the model's
// second-order terms leave a floor on ‖ΔH‖/‖H‖ that scales with the signal (≈ 5e-5 at 1e-4,
// 5e-7 at 1e-6, measured); the stop rule's tolerance sits above it. Cost weights on Ψ and ν:
// the cart-pole's (ρ_θ = ρ_ω = 10 on a hinge, ρ_p = ρ_v = 1 on a slide); S = R = 2 as in both
// paper plants.
constexpr double kMjcfHingeSpread = 1e-6;
constexpr double kMjcfSlideSpread = 1e-6;
constexpr double kMjcfSigma2 = 1e-10;
constexpr double kMjcfHingeWeight = 10.0;
constexpr double kMjcfSlideWeight = 1.0;
constexpr double kMjcfNetworkWeight = 2.0;
constexpr double kMjcfTol = 1e-5;

// Task: success if the final error ‖Ψ_T ./ s‖ / ‖Ψ_0 ./ s‖ (s the initial spread) is at most
// kMjcfTaskFinalFraction, no limit was hit and no hinge passed fall_angle. It runs
// max(T, kMjcfTaskSteps) control steps (slow closed-loop modes of weakly actuated models need
// more than one learning episode to decay 100-fold).
inline constexpr double kMjcfTaskFinalFraction = 0.01;
inline constexpr int kMjcfTaskSteps = 2000;

const PlantSpec& MjcfPlant();

}  // namespace epinet
