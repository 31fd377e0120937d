// Config → Settings, once (docs/architecture.md, "Settings are resolved once"): the one entry
// point that fills every default depending on other keys (through the plant's spec) and checks
// the whole. Every failure is a ConfigError naming the key.
#pragma once

#include "epinet/setup/settings.h"

namespace epinet {

// Fills the defaults that depend on other keys (T, sigma2, tol, W0, theta0_max, strategy) from
// the plant's spec, checks the whole (T ≥ p, shapes, ranges, combinations) and refuses a key the
// resolved plant and backend do not use. A plant that takes any model loads it here to count its
// mapped joints.  @throws ConfigError.
Settings Resolve(const Config& c, const ResolveOptions& options = {});

// The model-mapping rules of `epinet learn` once its flags are on top of the config, shared with
// the Python module and sweep points: a model given without a plant (`model_without_plant`: a
// --model flag and no --plant) is the plant that takes any model unless the config names one; a
// plant with no linear model runs on MuJoCo unless a backend was named; a model, joints or
// actuators need the MuJoCo backend otherwise.  @throws ConfigError.
void ApplyModelRules(Config& c, bool model_without_plant);

}  // namespace epinet
