#include "epinet/backends/factory.h"

#include "epinet/backends/linear_backend.h"
#include "epinet/backends/mujoco_backend.h"

namespace epinet {

std::unique_ptr<PlantBackend> MakeBackend(const Settings& s) {
  switch (s.backend) {
    case BackendKind::kLinear: return std::make_unique<LinearPlantBackend>();
    case BackendKind::kMujoco: return std::make_unique<MujocoBackend>(s);
  }
  throw ConfigError("unknown backend");
}

}  // namespace epinet
