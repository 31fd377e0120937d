// Small numeric helpers shared by every layer.
#pragma once

#include <Eigen/Dense>
#include <limits>
#include <cmath>

namespace epinet {

// Degrees → radians.
inline constexpr double kDeg = M_PI / 180.0;

// ‖X − Ref‖_F / ‖Ref‖_F; +inf when X is not finite or Ref is zero (no relative error to give).
inline double RelErr(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Ref) {
  const double ref = Ref.norm();
  if (!X.allFinite() || !(ref > 0)) return std::numeric_limits<double>::infinity();
  return (X - Ref).norm() / ref;
}

}  // namespace epinet
