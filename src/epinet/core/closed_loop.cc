#include "epinet/core/closed_loop.h"

namespace epinet {

ClosedLoopResult RunClosedLoop(Plant& plant, const Eigen::MatrixXd& W, const Eigen::VectorXd& Omega0,
                               const ClosedLoopOptions& o) {
  ClosedLoopResult r;
  Eigen::VectorXd Omega = Omega0, u;
  plant.Reset(Omega);
  if (o.observe) o.observe(0, Omega);
  for (int t = 0; t < o.steps; ++t) {
    u.noalias() = W * Omega;
    if (o.cost) r.cost += Omega.dot(o.cost->Q * Omega) + u.dot(o.cost->R * u);
    Omega = plant.Step(u);
    ++r.steps;
    if (!Omega.allFinite() || Omega.norm() > o.divergence_bound) {
      r.diverged = true;
      break;
    }
    if (o.observe) o.observe(t + 1, Omega);
    if (o.stop && o.stop(Omega)) {
      r.stopped = true;
      break;
    }
  }
  r.Omega = std::move(Omega);
  return r;
}

}  // namespace epinet
