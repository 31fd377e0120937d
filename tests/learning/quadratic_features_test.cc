// Quadratic features of the Q-function regression (learning/quadratic_features.h, docs/method.md
// §2): φ(z)'θ is the quadratic form z'Hz, packing round-trips, the Bellman row is φ(z) − γφ(z').
#include "epinet/learning/quadratic_features.h"

#include <gtest/gtest.h>

#include <random>

#include "epinet/core/initial_state.h"
#include "support/compare.h"

namespace epinet {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using testing::CompareMatrices;

TEST(Features, QuadraticFormAndPacking) {
  Rng rng(1);
  std::normal_distribution<double> nd;
  const int N = 7;
  MatrixXd H(N, N);
  for (int i = 0; i < N * N; ++i) H(i) = nd(rng);
  H = 0.5 * (H + H.transpose()).eval();
  VectorXd z(N), phi(FeatureCount(N));
  for (int i = 0; i < N; ++i) z(i) = nd(rng);
  QuadraticFeatures(z, phi);
  EXPECT_NEAR(phi.dot(PackSymmetric(H)), z.dot(H * z), 1e-12);
  EXPECT_TRUE(CompareMatrices(UnpackSymmetric(PackSymmetric(H), N), H, 0));
  VectorXd z2(N), bell(FeatureCount(N)), phi2(FeatureCount(N));
  for (int i = 0; i < N; ++i) z2(i) = nd(rng);
  BellmanFeatures(z, z2, 0.9, bell);
  QuadraticFeatures(z2, phi2);
  EXPECT_TRUE(CompareMatrices(bell, phi - 0.9 * phi2, 1e-14));
  EXPECT_EQ(FeatureCount(24), 300);  // n = 10, m = 2: p = 300 (docs/method.md §2)
}

// The first features of z = (a, b): a², 2ab, b² (row by row, off-diagonal products doubled).
TEST(Features, OrderIsTheUpperTriangleRowByRow) {
  VectorXd phi(FeatureCount(2));
  QuadraticFeatures(Eigen::Vector2d(3.0, 5.0), phi);
  EXPECT_EQ(phi, Eigen::Vector3d(9.0, 30.0, 25.0));
}

}  // namespace
}  // namespace epinet
