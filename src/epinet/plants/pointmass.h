// The paper's planar point mass (docs/method.md §3): two slides, a target p_T, W0 = 0.
#pragma once

#include "epinet/plants/plant_spec.h"

namespace epinet {

// Task check: the noise-free episode from Ω0 = [−p_T, 0, 0] ends within this fraction of |p_T|
// from the target.
inline constexpr double kPointMassTaskTolerance = 0.05;
// kPointMassTaskTolerance · |p_T|, the final-distance bound.
inline double PointMassTaskBound(const Settings& s) { return kPointMassTaskTolerance * s.target.norm(); }

const PlantSpec& PointMassPlant();

}  // namespace epinet
