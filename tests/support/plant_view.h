// Test helper: a plant's view (PlantSpec::View) of a loaded MJCF model, as the render job builds
// it: the plant's default settings (a generic plant's model given by `path`), its problem and
// its mapping and operating point of `m`.
#pragma once

#include <mujoco/mujoco.h>

#include <string>

#include "epinet/core/plant_view.h"
#include "epinet/plants/problem.h"
#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"

namespace epinet::testing {

// @throws ConfigError where the model does not fit the plant (e.g. no hinge for a cart-pole).
inline PlantView ViewOf(const std::string& plant, const mjModel* m, const std::string& path = "") {
  Config c;
  c.Set("plant", plant);
  const PlantSpec& spec = FindPlant(plant);
  if (!spec.has_linear_model()) c.Set("model", path);
  const Settings s = Resolve(c);
  Rng rng(s.seed);
  const Problem pr = BuildProblem(s, rng);
  MujocoModelInfo info;
  info.path = path;
  info.model = m;
  info.map = spec.MapModel(m, s);
  info.op = spec.OperatingPointOf(m, s);
  return spec.View(pr, info);
}

}  // namespace epinet::testing
