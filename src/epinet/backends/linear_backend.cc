#include "epinet/backends/linear_backend.h"

namespace epinet {

std::unique_ptr<Plant> LinearPlantBackend::MakePlant(const Problem& problem) const {
  return MakeLinearPlant(problem);
}

const PlantBackend& LinearBackend() {
  static const LinearPlantBackend backend;
  return backend;
}

}  // namespace epinet
