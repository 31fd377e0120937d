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
  // Clamps the actuator input F = b x of Step to [lo, hi] (a entries each, ±inf = unlimited: the
  // model's control range about its operating control) and counts the steps that clamped one,
  // as MuJoCo does with ctrlrange. Without a call, Step is A Ω + B u exactly.
  // @throws std::invalid_argument on sizes other than a, or lo > hi.
  void SetActuatorLimits(const VectorXd& lo, const VectorXd& hi);
  LimitCounts limit_counts() const override { return counts_; }

 private:
  DiscretePlant plant_;
  MatrixXd b_;
  double dt_;
  AugmentedSystem sys_;
  VectorXd Omega_, next_;
  MatrixXd b_lesioned_;  // b with the lesioned columns zeroed (the clamped Step's readout)
  VectorXd lo_, hi_, F_;  // actuator limits (empty: none)
  LimitCounts counts_;
};

}  // namespace epinet
