#include "epinet/core/kinds.h"

#include "epinet/core/error.h"

namespace epinet {

const char* ToString(PlantKind k) {
  switch (k) {
    case PlantKind::kCartPole: return "cartpole";
    case PlantKind::kMjcf: return "mjcf";
    default: return "pointmass";
  }
}
const char* ToString(BackendKind k) { return k == BackendKind::kMujoco ? "mujoco" : "linear"; }

PlantKind ParsePlantKind(const std::string& name) {
  if (name == "pointmass") return PlantKind::kPointMass;
  if (name == "cartpole") return PlantKind::kCartPole;
  if (name == "mjcf") return PlantKind::kMjcf;
  throw ConfigError("unknown plant \"" + name + "\" (expected pointmass, cartpole or mjcf)");
}

std::vector<std::string> PlantNames() {
  return {ToString(PlantKind::kPointMass), ToString(PlantKind::kCartPole), ToString(PlantKind::kMjcf)};
}

BackendKind ParseBackendKind(const std::string& name) {
  if (name == "linear") return BackendKind::kLinear;
  if (name == "mujoco") return BackendKind::kMujoco;
  throw ConfigError("unknown backend \"" + name + "\" (expected linear or mujoco)");
}

}  // namespace epinet
