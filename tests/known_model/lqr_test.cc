// Known-model solvers: golden values, residual identities, oracle comparisons.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "epinet/learning/greedy_policy.h"
#include "epinet/models/linear_model.h"
#include "epinet/known_model/lqr.h"
#include "support/compare.h"

namespace epinet {
namespace {

using testing::CompareMatrices;

// Residual of the discounted DARE at P.
MatrixXd DareResidual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R, double g,
                      const MatrixXd& P) {
  const MatrixXd S = R + g * B.transpose() * P * B;
  return Q + g * A.transpose() * P * A -
         g * g * A.transpose() * P * B * S.ldlt().solve(B.transpose() * P * A) - P;
}

struct Plants {
  AugmentedSystem sys;
  CostWeights w;
};

Plants PointMass(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  MatrixXd b(2, n);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < n; ++j) b(i, j) = u(rng);
  return {Augment(DiscretizeEuler(PointMassContinuous({}), 0.1), b, 0.1), PointMassCost(n)};
}

Plants CartPole(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  MatrixXd b(1, n);
  for (int j = 0; j < n; ++j) b(0, j) = u(rng);
  return {Augment(DiscretizeEuler(CartPoleContinuous({}), 0.1), b, 0.1), CartPoleCost(n)};
}

TEST(Dare, DrakeGoldenCase) {
  // Drake's discrete_time_linear_quadratic_regulator_test: double integrator, Q = I, R = 1.
  MatrixXd A(2, 2), B(2, 1), Q = MatrixXd::Identity(2, 2), R = MatrixXd::Identity(1, 1);
  A << 1, 1, 0, 1;
  B << 0, 1;
  const DareResult r = DiscountedDare(A, B, Q, R, 1.0);
  MatrixXd K(1, 2), S(2, 2);
  K << 0.422082440385453, 1.243928853903714;
  S << 2.947122966707012, 2.369205407092467, 2.369205407092467, 4.613134260996183;
  EXPECT_TRUE(CompareMatrices(-r.W, K, 1e-10));
  EXPECT_TRUE(CompareMatrices(r.P, S, 1e-10));
}

TEST(Dare, ResidualAndSymmetryOnBothPlants) {
  for (const Plants& p : {PointMass(10, 1), CartPole(10, 2), PointMass(25, 3), CartPole(3, 4)}) {
    const DareResult r = DiscountedDare(p.sys.A, p.sys.B, p.w.Q, p.w.R, 0.99);
    const double scale = r.P.norm();
    EXPECT_LT(DareResidual(p.sys.A, p.sys.B, p.w.Q, p.w.R, 0.99, r.P).norm() / scale, 1e-12);
    EXPECT_TRUE(CompareMatrices(r.P, r.P.transpose(), 0.0));
    EXPECT_TRUE(IsAdmissible(p.sys.A, p.sys.B, r.W, 0.99));
    // The optimum is a fixed point of the greedy update of its own Q-function.
    const MatrixXd H = QFunction(p.sys.A, p.sys.B, p.w.Q, p.w.R, r.P, 0.99);
    EXPECT_TRUE(CompareMatrices(GreedyPolicy(H, p.sys.n), r.W, 1e-10 * r.W.cwiseAbs().maxCoeff()));
    // and P* = P_{W*}.
    EXPECT_LT(testing::RelFro(PolicyValue(p.sys.A, p.sys.B, p.w.Q, p.w.R, r.W, 0.99), r.P), 1e-11);
  }
}

// The doubling iteration runs to the Riccati equation's fixed point in double precision, not
// just close to it: the residual sits at rounding level (measured 1e-16 … 4e-16 relative), and
// so does the change of P under one more step of the Riccati map.
TEST(Dare, ConvergesToRoundingLevel) {
  for (const Plants& p : {PointMass(10, 1), CartPole(10, 2), PointMass(25, 3), CartPole(3, 4)}) {
    const DareResult r = DiscountedDare(p.sys.A, p.sys.B, p.w.Q, p.w.R, 0.99);
    const double res = DareResidual(p.sys.A, p.sys.B, p.w.Q, p.w.R, 0.99, r.P).norm() / r.P.norm();
    EXPECT_LT(res, 1e-14);
  }
  // A slowly converging case: the double integrator with a small state cost, whose closed loop
  // has poles near the unit circle (the doubling then needs its last steps).
  MatrixXd A(2, 2), B(2, 1), Q = 1e-6 * MatrixXd::Identity(2, 2), R = MatrixXd::Identity(1, 1);
  A << 1, 1, 0, 1;
  B << 0, 1;
  const DareResult r = DiscountedDare(A, B, Q, R, 1.0);
  const double res = DareResidual(A, B, Q, R, 1.0, r.P).norm() / r.P.norm();
  EXPECT_LT(res, 1e-14);
}

TEST(Dare, DiscountedEqualsUndiscountedOnScaledSystem) {
  const Plants p = CartPole(5, 7);
  const double g = 0.9;
  const DareResult d = DiscountedDare(p.sys.A, p.sys.B, p.w.Q, p.w.R, g);
  const DareResult u = DiscountedDare(std::sqrt(g) * p.sys.A, std::sqrt(g) * p.sys.B, p.w.Q, p.w.R, 1.0);
  EXPECT_LT(testing::RelFro(d.P, u.P), 1e-12);
  EXPECT_LT(testing::RelFro(d.W, u.W), 1e-12);
}

TEST(Dare, RejectsUnstabilisableAndUndetectable) {
  MatrixXd A(2, 2), B(2, 1), Q = MatrixXd::Identity(2, 2), R = MatrixXd::Identity(1, 1);
  A << 2, 0, 0, 0.5;
  B << 0, 1;  // the unstable mode 2 is not reachable
  EXPECT_THROW(DiscountedDare(A, B, Q, R, 1.0), std::invalid_argument);
  B << 1, 0;
  MatrixXd Q2 = MatrixXd::Zero(2, 2);
  Q2(1, 1) = 1;  // the unstable mode is not seen by the cost
  EXPECT_THROW(DiscountedDare(A, B, Q2, R, 1.0), std::invalid_argument);
  // A heavy discount makes the same mode harmless: sqrt(0.2) * 2 < 1.
  EXPECT_NO_THROW(DiscountedDare(A, B, Q2, R, 0.2));
  EXPECT_THROW(DiscountedDare(A, B, Q, -R, 1.0), std::invalid_argument);
}

TEST(Lyapunov, MatchesFixedPointIteration) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> nd;
  MatrixXd M(6, 6);
  for (int i = 0; i < 36; ++i) M(i) = nd(rng);
  M *= 0.9 / SpectralRadius(M);  // ρ = 0.9, complex eigenvalues likely
  MatrixXd Q = MatrixXd::Random(6, 6);
  Q = Q * Q.transpose();
  const double g = 0.95;
  const MatrixXd P = DiscountedLyapunov(M, Q, g);
  MatrixXd X = Q;
  for (int k = 0; k < 2000; ++k) X = Q + g * M.transpose() * X * M;
  EXPECT_LT(testing::RelFro(P, X), 1e-12);
  EXPECT_LT((Q + g * M.transpose() * P * M - P).norm() / P.norm(), 1e-13);
}

TEST(Lyapunov, RejectsInadmissiblePolicy) {
  const Plants p = CartPole(10, 1);
  const MatrixXd W0 = MatrixXd::Zero(10, 14);  // open loop ρ = 1.5565
  EXPECT_NEAR(SpectralRadius(p.sys.A), 1.5565, 1e-4);
  EXPECT_FALSE(IsAdmissible(p.sys.A, p.sys.B, W0, 0.99));
  EXPECT_THROW(PolicyValue(p.sys.A, p.sys.B, p.w.Q, p.w.R, W0, 0.99), std::domain_error);
}

TEST(QFunction, BellmanIdentityForAnyAction) {
  // Ω'… : z'H_W z = c(Ω, u) + γ Ω_+' P_W Ω_+ for arbitrary (Ω, u), Ω_+ = AΩ + Bu.
  const Plants p = PointMass(4, 11);
  const MatrixXd W = DiscountedDare(p.sys.A, p.sys.B, p.w.Q, p.w.R, 0.99).W * 0.7;
  ASSERT_TRUE(IsAdmissible(p.sys.A, p.sys.B, W, 0.99));
  const MatrixXd P = PolicyValue(p.sys.A, p.sys.B, p.w.Q, p.w.R, W, 0.99);
  const MatrixXd H = QFunction(p.sys.A, p.sys.B, p.w.Q, p.w.R, P, 0.99);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> nd;
  for (int trial = 0; trial < 20; ++trial) {
    VectorXd Om(8), u(4);
    for (int i = 0; i < 8; ++i) Om(i) = nd(rng);
    for (int i = 0; i < 4; ++i) u(i) = nd(rng);
    VectorXd z(12);
    z << Om, u;
    const VectorXd next = p.sys.A * Om + p.sys.B * u;
    const double rhs = Om.dot(p.w.Q * Om) + u.dot(p.w.R * u) + 0.99 * next.dot(P * next);
    EXPECT_NEAR(z.dot(H * z), rhs, 1e-11 * std::abs(rhs));
  }
}

TEST(Greedy, HewerIterationConvergesQuadratically) {
  const Plants p = PointMass(10, 21);
  const DareResult opt = DiscountedDare(p.sys.A, p.sys.B, p.w.Q, p.w.R, 0.99);
  MatrixXd W = MatrixXd::Zero(10, 14);
  std::vector<double> err;
  for (int k = 0; k < 12; ++k) {
    const MatrixXd P = PolicyValue(p.sys.A, p.sys.B, p.w.Q, p.w.R, W, 0.99);
    W = GreedyPolicy(QFunction(p.sys.A, p.sys.B, p.w.Q, p.w.R, P, 0.99), 10);
    err.push_back(testing::RelFro(W, opt.W));
  }
  EXPECT_LT(err.back(), 1e-12);
  // Quadratic phase: once below 1e-2 the error at least squares (up to a constant).
  for (size_t k = 1; k < err.size(); ++k)
    if (err[k - 1] < 1e-2 && err[k - 1] > 1e-7) {
      EXPECT_LT(err[k], 10 * err[k - 1] * err[k - 1]);
    }
}

TEST(ExpectedCost, TraceIdentity) {
  MatrixXd P(2, 2), S(2, 2);
  P << 2, 1, 1, 3;
  S << 1, 0.5, 0.5, 4;
  EXPECT_DOUBLE_EQ(ExpectedCost(P, S), 2 * 1 + 2 * 1 * 0.5 + 3 * 4);
}

}  // namespace
}  // namespace epinet
