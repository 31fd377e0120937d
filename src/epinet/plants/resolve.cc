#include "epinet/plants/resolve.h"

#include <filesystem>

#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"

namespace epinet {

void ApplyModelRules(Config& c, bool model_without_plant) {
  if (model_without_plant && !c.Given("plant")) c.values.plant = AnyModelPlant().name();
  const PlantSpec& spec = FindPlant(c.values.plant);
  if (!spec.has_linear_model() && !c.Given("backend")) c.values.backend = BackendKind::kMujoco;
  if (spec.has_linear_model() && c.values.backend != BackendKind::kMujoco &&
      (!c.values.model.empty() || !c.values.joints.empty() || !c.values.actuators.empty()))
    throw ConfigError("--model, --joints and --actuators need --backend mujoco");
}

Settings Resolve(const Config& c, const ResolveOptions& options) {
  Settings s = c.values;
  // A model file named relative to the working directory is recorded absolute, so that the run's
  // config.json — and a policy read back by render, roa or Python's load — finds it from anywhere.
  if (!s.model.empty() && std::filesystem::path(s.model).is_relative()) {
    std::error_code ec;
    const std::filesystem::path abs = std::filesystem::absolute(s.model, ec);
    if (!ec) s.model = abs.lexically_normal().string();
  }
  const PlantSpec& spec = FindPlant(s.plant);
  if (!spec.has_linear_model()) {
    if (s.backend == BackendKind::kLinear && c.Given("backend"))
      throw ConfigError(std::string("plant \"") + spec.name() +
                        "\" runs on the MuJoCo backend only (its linear model is MuJoCo's linearisation)");
    s.backend = BackendKind::kMujoco;
  }
  if (s.W0 == InitialPolicy::kNominal && !spec.has_nominal_W0()) {
    std::string with;
    for (const PlantSpec* p : Plants())
      if (p->has_nominal_W0()) with += (with.empty() ? "" : ", ") + std::string(p->name());
    throw ConfigError(std::string("W0 \"nominal\" is not defined for plant \"") + spec.name() + "\" (it is for: " + with +
                      ")");
  }
  s.used = AlwaysUsedKeys();
  spec.Resolve(c, s, options);
  for (const std::string& key : c.null_keys)
    if (s.used.count(key))
      throw ConfigError("config key \"" + key + "\" is null, but plant \"" + spec.name() + "\" on the " +
                        ToString(s.backend) + " backend uses it (give a value, or leave the key out for its default)");
  if (!options.allow_unused_keys)
    for (const std::string& key : c.given)
      if (!s.used.count(key))
        throw ConfigError("config key \"" + key + "\" is not used by plant \"" + spec.name() + "\" on the " +
                          ToString(s.backend) + " backend");
  return s;
}

}  // namespace epinet
