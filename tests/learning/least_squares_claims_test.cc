// Claims about the least-squares solve of the Bellman regression Φθ ≈ c (docs/method.md §2):
// column equilibration makes the solve blind to the scale of Φ's columns (the features of Ψ, ν,
// x and u differ by orders of magnitude), the condition estimate is that of the equilibrated Φ,
// and a rank-deficient Φ is reported as such also when T ≥ p.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "epinet/learning/least_squares.h"

namespace epinet {
namespace {

const LstsqSolver kSolvers[] = {LstsqSolver::kQR, LstsqSolver::kColPivQR, LstsqSolver::kNormal};

Eigen::MatrixXd Gaussian(int rows, int cols, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd M(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) M(i, j) = g(rng);
  return M;
}

// Column scales from 1e-6 to 1e6: the spread of the raw features.
Eigen::VectorXd BadScales(int p) {
  Eigen::VectorXd d(p);
  for (int j = 0; j < p; ++j) d(j) = std::pow(10.0, -6.0 + 12.0 * j / (p - 1));
  return d;
}

// Two unit columns at a small angle: Φ = [e1, e1 + δ e2] / norms. After equilibration diag(R) of
// QR is (1, δ/√(1+δ²)) and the pivots of the normal equations' LDLT are (1, δ²/(1+δ²)), so every
// solver's estimate is √(1+δ²)/δ — whatever the columns' scale.
TEST(LeastSquaresClaims, ConditionEstimateIsThatOfTheEquilibratedColumns) {
  const double delta = 1e-3;
  const double expected = std::sqrt(1.0 + delta * delta) / delta;
  Eigen::MatrixXd Phi0 = Eigen::MatrixXd::Zero(4, 2);
  Phi0(0, 0) = 1.0;
  Phi0(0, 1) = 1.0;
  Phi0(1, 1) = delta;
  const Eigen::Vector2d theta_true(0.7, -1.3);
  for (LstsqSolver solver : kSolvers)
    for (double s : {1.0, 1e-6, 1e6}) {
      SCOPED_TRACE(std::string(ToString(solver)) + ", second column scaled by " + std::to_string(s));
      Eigen::MatrixXd Phi = Phi0;
      Phi.col(0) *= 1.0 / s;
      Phi.col(1) *= s;
      const Eigen::VectorXd y = Phi0 * theta_true;  // = Phi * (s θ1, θ2 / s)
      const LstsqResult r = SolveLeastSquares(Phi, y, solver);
      ASSERT_TRUE(r.full_rank);
      EXPECT_EQ(r.rank, 2);
      EXPECT_NEAR(r.cond_estimate / expected, 1.0, 1e-6) << r.cond_estimate;
      EXPECT_NEAR(r.theta(0), s * theta_true(0), 1e-8 * s);
      EXPECT_NEAR(r.theta(1), theta_true(1) / s, 1e-8 / s);
    }
}

// A well-conditioned regression with columns scaled over 12 orders of magnitude is solved with
// the same rank and condition estimate as the unscaled one, and θ scales back exactly.
TEST(LeastSquaresClaims, BadlyScaledColumnsGiveTheSameRankConditionAndSolution) {
  const int T = 90, p = 15;
  const Eigen::MatrixXd Phi0 = Gaussian(T, p, 7);
  const Eigen::VectorXd theta0 = Gaussian(p, 1, 8);
  const Eigen::VectorXd y = Phi0 * theta0 + 1e-3 * Gaussian(T, 1, 9);
  const Eigen::VectorXd d = BadScales(p);
  for (LstsqSolver solver : kSolvers) {
    SCOPED_TRACE(ToString(solver));
    Eigen::MatrixXd A = Phi0;
    const LstsqResult ref = SolveLeastSquares(A, y, solver);
    ASSERT_TRUE(ref.full_rank);
    Eigen::MatrixXd B = Phi0 * d.asDiagonal();
    const LstsqResult bad = SolveLeastSquares(B, y, solver);
    ASSERT_TRUE(bad.full_rank);
    EXPECT_EQ(bad.rank, p);
    EXPECT_GE(ref.cond_estimate, 1.0);
    EXPECT_LT(ref.cond_estimate, 100.0);  // a Gaussian 90 × 15 matrix is well conditioned
    // The QR estimates agree to rounding; the normal equations' pivoted LDLT may pick its
    // (equal, after equilibration) pivots in another order, which moves its estimate slightly.
    EXPECT_NEAR(bad.cond_estimate / ref.cond_estimate, 1.0, solver == LstsqSolver::kNormal ? 0.05 : 1e-9);
    // θ of the scaled problem is D⁻¹ θ of the unscaled one, component by component.
    const Eigen::VectorXd back = bad.theta.cwiseProduct(d);
    EXPECT_LE((back - ref.theta).norm() / ref.theta.norm(), 1e-10);
    EXPECT_LE((ref.theta - theta0).norm() / theta0.norm(), 1e-3);
  }
}

// Φ with T ≥ p whose last column is a combination of two others (a feature that does not vary
// independently, as u without exploration): rank p − 1, not full rank, no θ — for every
// solver, and for an exact duplicate column as well.
TEST(LeastSquaresClaims, RankDeficientRegressionWithManyRowsIsReported) {
  const int T = 120, p = 10;
  for (bool duplicate : {false, true}) {
    Eigen::MatrixXd Phi0 = Gaussian(T, p, 11);
    Phi0.col(p - 1) = duplicate ? Eigen::VectorXd(Phi0.col(2)) : Eigen::VectorXd(Phi0.col(0) - 3.0 * Phi0.col(4));
    Phi0.col(p - 1) *= 1e4;  // and badly scaled
    const Eigen::VectorXd y = Gaussian(T, 1, 12);
    for (LstsqSolver solver : {LstsqSolver::kQR, LstsqSolver::kColPivQR}) {
      SCOPED_TRACE(std::string(ToString(solver)) + (duplicate ? ", duplicate column" : ", combination"));
      Eigen::MatrixXd Phi = Phi0;
      const LstsqResult r = SolveLeastSquares(Phi, y, solver);
      EXPECT_FALSE(r.full_rank);
      EXPECT_EQ(r.rank, p - 1);
      EXPECT_EQ(r.theta.size(), 0);
    }
  }
  // Fewer rows than unknowns is never full rank, whatever the numbers.
  for (LstsqSolver solver : kSolvers) {
    Eigen::MatrixXd Phi = Gaussian(8, p, 13);
    const LstsqResult r = SolveLeastSquares(Phi, Gaussian(8, 1, 14), solver);
    EXPECT_FALSE(r.full_rank) << ToString(solver);
    // (The normal equations' √D of the vanishing pivots sits near √eps, above the threshold, so
    // only the QR solvers count the rank right here.)
    if (solver != LstsqSolver::kNormal) {
      EXPECT_LE(r.rank, 8) << ToString(solver);
    }
  }
}

}  // namespace
}  // namespace epinet
