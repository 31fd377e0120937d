#include "epinet/models/linear_plant.h"

#include <stdexcept>
#include <string>

namespace epinet {

LinearPlant::LinearPlant(DiscretePlant plant, MatrixXd b, double dt)
    : plant_(std::move(plant)), b_(std::move(b)), dt_(dt), sys_(Augment(plant_, b_, dt_)), b_lesioned_(b_) {
  Omega_ = VectorXd::Zero(sys_.A.rows());
  next_ = Omega_;
}

void LinearPlant::Reset(const VectorXd& Omega0) {
  if (Omega0.size() != sys_.A.rows())
    throw std::invalid_argument("Reset: state has size " + std::to_string(Omega0.size()) +
                                ", expected " + std::to_string(sys_.A.rows()));
  Omega_ = Omega0;
}

const VectorXd& LinearPlant::Step(const VectorXd& u) {
  next_.noalias() = sys_.A * Omega_;
  next_.noalias() += sys_.B * u;
  if (lo_.size()) {
    // [Ψ; ν]' = Ad [Ψ; ν] + Bd clamp(b x); x' = x + dt u as above.
    const Eigen::Index s = plant_.Ad.rows();
    F_.noalias() = b_lesioned_ * Omega_.tail(sys_.n);
    const VectorXd clamped = F_.cwiseMax(lo_).cwiseMin(hi_);
    if (clamped != F_) ++counts_.ctrl_clamped;
    next_.head(s).noalias() = plant_.Ad * Omega_.head(s);
    next_.head(s).noalias() += plant_.Bd * clamped;
  }
  Omega_.swap(next_);
  return Omega_;
}

void LinearPlant::SetActuatorLimits(const VectorXd& lo, const VectorXd& hi) {
  const Eigen::Index a = plant_.Bd.cols();
  if (lo.size() != a || hi.size() != a)
    throw std::invalid_argument("SetActuatorLimits: limits need " + std::to_string(a) + " entries each");
  if ((lo.array() > hi.array()).any()) throw std::invalid_argument("SetActuatorLimits: lo > hi");
  lo_ = lo;
  hi_ = hi;
}

const VectorXd& LinearPlant::StepActuators(const VectorXd& F) {
  if (F.size() != plant_.Bd.cols())
    throw std::invalid_argument("StepActuators: input has size " + std::to_string(F.size()) + ", expected " +
                                std::to_string(plant_.Bd.cols()));
  const Eigen::Index s = plant_.Ad.rows();
  next_ = Omega_;
  next_.head(s).noalias() = plant_.Ad * Omega_.head(s);
  next_.head(s).noalias() += plant_.Bd * F;
  Omega_.swap(next_);
  return Omega_;
}

std::vector<double> LinearPlant::SaveState() const { return {Omega_.data(), Omega_.data() + Omega_.size()}; }

void LinearPlant::RestoreState(const std::vector<double>& state) {
  if (static_cast<Eigen::Index>(state.size()) != Omega_.size())
    throw std::invalid_argument("RestoreState: state has " + std::to_string(state.size()) + " values, expected " +
                                std::to_string(Omega_.size()));
  Omega_ = Eigen::Map<const VectorXd>(state.data(), Omega_.size());
}

void LinearPlant::SetLesion(const std::vector<int>& units) {
  sys_ = Augment(plant_, b_, dt_, units);
  b_lesioned_ = LesionReadout(b_, units);
}

}  // namespace epinet
