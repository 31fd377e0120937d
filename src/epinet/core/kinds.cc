#include "epinet/core/kinds.h"

#include "epinet/core/error.h"

namespace epinet {

const char* ToString(PlantKind k) { return k == PlantKind::kCartPole ? "cartpole" : "pointmass"; }
const char* ToString(BackendKind k) { return k == BackendKind::kMujoco ? "mujoco" : "linear"; }

PlantKind ParsePlantKind(const std::string& name) {
  if (name == "pointmass") return PlantKind::kPointMass;
  if (name == "cartpole") return PlantKind::kCartPole;
  throw ConfigError("unknown plant \"" + name + "\" (expected pointmass or cartpole)");
}

std::vector<std::string> PlantNames() {
  return {ToString(PlantKind::kPointMass), ToString(PlantKind::kCartPole)};
}

BackendKind ParseBackendKind(const std::string& name) {
  if (name == "linear") return BackendKind::kLinear;
  if (name == "mujoco") return BackendKind::kMujoco;
  throw ConfigError("unknown backend \"" + name + "\" (expected linear or mujoco)");
}

}  // namespace epinet
