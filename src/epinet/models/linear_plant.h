// Ω_{t+1} = A Ω_t + B u_t with a lesionable readout (docs/method.md §1).
#pragma once

#include "epinet/models/linear_model.h"
#include "epinet/core/plant.h"

namespace epinet {

class LinearPlant final : public Plant {
 public:
  // @throws std::invalid_argument if the shapes disagree.
  LinearPlant(DiscretePlant plant, MatrixXd b, double dt);

  int state_dim() const override { return static_cast<int>(sys_.A.rows()); }
  int input_dim() const override { return sys_.n; }
  void Reset(const VectorXd& Omega0) override;
  const VectorXd& Step(const VectorXd& u) override;
  const VectorXd& state() const override { return Omega_; }
  void SetLesion(const std::vector<int>& units) override;
  int actuator_dim() const override { return static_cast<int>(plant_.Bd.cols()); }
  // [Ψ; ν]_{t+1} = Ad [Ψ; ν]_t + Bd F, x_{t+1} = x_t.
  const VectorXd& StepActuators(const VectorXd& F) override;
  std::vector<double> SaveState() const override;  // Ω
  void RestoreState(const std::vector<double>& state) override;

  const AugmentedSystem& system() const { return sys_; }

 private:
  DiscretePlant plant_;
  MatrixXd b_;
  double dt_;
  AugmentedSystem sys_;
  VectorXd Omega_, next_;
};

}  // namespace epinet
