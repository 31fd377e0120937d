// The one place that maps a BackendKind to its implementation.
#pragma once

#include <memory>

#include "epinet/backends/backend.h"
#include "epinet/setup/settings.h"

namespace epinet {

// The backend named by settings.backend: LinearPlantBackend, or MujocoBackend (which loads and
// linearises the model).  @throws ConfigError as MujocoBackend does.
std::unique_ptr<PlantBackend> MakeBackend(const Settings& resolved);

}  // namespace epinet
