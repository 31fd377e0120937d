// The paper's linear Euler model as a backend (docs/method.md §1–§4).
#pragma once

#include <memory>

#include "epinet/backends/backend.h"

namespace epinet {

class LinearPlantBackend final : public PlantBackend {
 public:
  std::unique_ptr<Plant> MakePlant(const Problem& problem) const override;
};

// A shared instance (stateless).
const PlantBackend& LinearBackend();

}  // namespace epinet
