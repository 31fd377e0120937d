// Small numeric helpers shared by every layer.
#pragma once

#include <Eigen/Dense>
#include <cmath>

namespace epinet {

// Degrees → radians.
inline constexpr double kDeg = M_PI / 180.0;

// ‖X − Ref‖_F / ‖Ref‖_F.
inline double RelErr(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Ref) {
  return (X - Ref).norm() / Ref.norm();
}

}  // namespace epinet
