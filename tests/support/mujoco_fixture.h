// Shared helpers of the MuJoCo tests: a fixture that turns MuJoCo's error and warning
// callbacks into test failures, model paths, and a matrix comparison that reports the worst
// entry and both matrices.
#pragma once

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <sstream>
#include <stdexcept>
#include <string>

namespace epinet::mjtest {

inline std::string ModelPath(const std::string& file) { return std::string(EPINET_SOURCE_DIR) + "/models/" + file; }
inline std::string TestDataPath(const std::string& file) { return std::string(EPINET_SOURCE_DIR) + "/tests/data/" + file; }

// Any mju_error or mju_warning during a test fails it; an error also throws (as MuJoCo's own
// test fixture does) so that MuJoCo never continues in an undefined state or calls exit().
class MujocoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    mju_user_error = [](const char* msg) {
      ADD_FAILURE() << "MuJoCo error: " << msg;
      throw std::runtime_error(std::string("MuJoCo error: ") + msg);
    };
    mju_user_warning = [](const char* msg) { ADD_FAILURE() << "MuJoCo warning: " << msg; };
  }
  void TearDown() override {
    mju_user_error = nullptr;
    mju_user_warning = nullptr;
  }
};

inline ::testing::AssertionResult MatricesNear(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double atol) {
  if (a.rows() != b.rows() || a.cols() != b.cols())
    return ::testing::AssertionFailure() << "shape " << a.rows() << "x" << a.cols() << " vs " << b.rows() << "x"
                                         << b.cols();
  Eigen::Index r = 0, c = 0;
  const double worst = (a - b).cwiseAbs().maxCoeff(&r, &c);
  if (worst <= atol) return ::testing::AssertionSuccess() << "worst difference " << worst;
  std::ostringstream o;
  o.precision(15);
  o << "worst difference " << worst << " > " << atol << " at (" << r << ", " << c << "): " << a(r, c) << " vs "
    << b(r, c) << "\nfirst:\n" << a << "\nsecond:\n" << b;
  return ::testing::AssertionFailure() << o.str();
}

}  // namespace epinet::mjtest
