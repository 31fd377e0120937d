#include "epinet/core/kinds.h"

#include "epinet/core/error.h"

namespace epinet {

const char* ToString(BackendKind k) { return k == BackendKind::kMujoco ? "mujoco" : "linear"; }

BackendKind ParseBackendKind(const std::string& name) {
  if (name == "linear") return BackendKind::kLinear;
  if (name == "mujoco") return BackendKind::kMujoco;
  throw ConfigError("unknown backend \"" + name + "\" (expected linear or mujoco)");
}

}  // namespace epinet
