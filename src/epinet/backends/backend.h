// The interface between a learner run and the simulation it drives (docs/method.md §6).
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <memory>

#include "epinet/core/plant.h"
#include "epinet/plants/problem.h"

namespace epinet {

// What a simulation backend supplies to `learn`. Implementations: LinearPlantBackend (the
// paper's Euler model) and MujocoBackend; MakeBackend (factory.h) picks one from the settings.
class PlantBackend {
 public:
  virtual ~PlantBackend() = default;
  // Completes a problem built by BuildProblem (same b, same generator state): the reference
  // map W* is computed for, the paper model where the backend defines it, backend_info, W0.
  virtual void Prepare(Problem& problem) const { (void)problem; }
  virtual std::unique_ptr<Plant> MakePlant(const Problem& problem) const = 0;
  // Task failure that ends a run as "fell" (empty = none).
  virtual std::function<bool(const Eigen::VectorXd&)> FellPredicate(const Problem& problem) const {
    (void)problem;
    return {};
  }
};
}  // namespace epinet
