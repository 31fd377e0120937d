// Test helper: the least-squares oracle of the solver tests.
#pragma once

#include <Eigen/Dense>

namespace epinet::testing {

// The least-squares solution argmin ‖Φθ − y‖ in 64-bit-mantissa arithmetic (long double),
// column-equilibrated Householder QR: ~2048× more precise than any double solver.
inline Eigen::VectorXd LongDoubleLeastSquares(const Eigen::MatrixXd& Phi, const Eigen::VectorXd& y) {
  using MatL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  using VecL = Eigen::Matrix<long double, Eigen::Dynamic, 1>;
  MatL A = Phi.cast<long double>();
  VecL d = A.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < A.cols(); ++j) A.col(j) /= d(j);
  VecL x = A.householderQr().solve(VecL(y.cast<long double>()));
  return (x.array() / d.array()).matrix().cast<double>();
}

}  // namespace epinet::testing
