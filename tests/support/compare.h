// Test helpers: matrix comparison that reports the worst entry (after Drake's CompareMatrices).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <sstream>

namespace epinet::testing {

inline ::testing::AssertionResult CompareMatrices(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                                  double tol, bool relative = false) {
  if (a.rows() != b.rows() || a.cols() != b.cols())
    return ::testing::AssertionFailure() << "shape " << a.rows() << "×" << a.cols() << " vs " << b.rows()
                                         << "×" << b.cols();
  const double scale = relative ? std::max(1e-300, b.cwiseAbs().maxCoeff()) : 1.0;
  Eigen::Index r = 0, c = 0;
  const double worst = (a - b).cwiseAbs().maxCoeff(&r, &c) / scale;
  if (worst <= tol) return ::testing::AssertionSuccess();
  std::ostringstream o;
  o << "worst " << (relative ? "relative " : "") << "difference " << worst << " > " << tol << " at (" << r
    << ", " << c << "): " << a(r, c) << " vs " << b(r, c) << "\nfirst:\n"
    << a << "\nsecond:\n"
    << b;
  return ::testing::AssertionFailure() << o.str();
}

inline double RelFro(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / b.norm(); }

}  // namespace epinet::testing
