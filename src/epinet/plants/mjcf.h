// The generic MJCF plant (docs/method.md §9): any model's slide and hinge joints about an
// operating point, on MuJoCo only, learned by discount annealing from W0 = 0 with small-signal
// data by default.
#pragma once

#include "epinet/core/math.h"
#include "epinet/plants/plant_spec.h"

namespace epinet {

// Defaults per mapped joint type: the half-width of the initial pose spread (rad for a hinge, m
// for a slide) is small-signal, and so is the exploration variance derived from it
// (plants/mjcf_defaults.h), so that the data stay in the model's linear regime and off its limits: at a generic operating point the model's
// second-order terms leave a floor on ‖ΔH‖/‖H‖ that scales with the signal (≈ 5e-5 at 1e-4,
// 5e-7 at 1e-6, measured); the stop rule's tolerance sits above it. Cost weights on Ψ and ν:
// the cart-pole's (ρ_θ = ρ_ω = 10 on a hinge, ρ_p = ρ_v = 1 on a slide); S = R = 2 as in both
// paper plants.
constexpr double kMjcfHingeSpread = 1e-6;
constexpr double kMjcfSlideSpread = 1e-6;
constexpr double kMjcfHingeWeight = 10.0;
constexpr double kMjcfSlideWeight = 1.0;
constexpr double kMjcfNetworkWeight = 2.0;
constexpr double kMjcfTol = 1e-5;

// Task: from a perturbation of fixed physical size, every mapped joint displaced at once by
// kMjcfTaskHinge (a hinge) or kMjcfTaskSlide (a slide), at most half the way to a limited joint's
// range end, and scaled down where W* on the linearisation would need more than
// kMjcfTaskCtrlShare of a limited actuator's room to its ctrlrange or swing a joint beyond
// kMjcfTaskPeakHinge / kMjcfTaskPeakSlide along that linear closed loop (what the actuators can
// reject while the hinges stay small-angle; the share leaves a margin for the nonlinear plant),
// the noise-free
// closed loop on MuJoCo runs max(T, kMjcfTaskSteps) control steps
// (slow closed-loop modes of weakly actuated models need more than one learning episode to decay
// 100-fold); success if the final error ‖Ψ_T ./ d‖ / ‖Ψ_0 ./ d‖ (d the perturbation) is at most
// kMjcfTaskFinalFraction, no hinge passed fall_angle and it did not diverge. Steps at a control
// or joint limit are counted and reported (returning in spite of them is the task).
inline constexpr double kMjcfTaskHinge = 2.0 * kDeg;  // rad
inline constexpr double kMjcfTaskSlide = 0.02;                // m
inline constexpr double kMjcfTaskCtrlShare = 0.5;
inline constexpr double kMjcfTaskPeakHinge = 10.0 * kDeg;  // rad
inline constexpr double kMjcfTaskPeakSlide = 1.0;          // m
inline constexpr double kMjcfTaskFinalFraction = 0.01;
inline constexpr int kMjcfTaskSteps = 2000;

const PlantSpec& MjcfPlant();

}  // namespace epinet
