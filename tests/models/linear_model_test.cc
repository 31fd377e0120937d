// The paper's plant models (docs/method.md §3, §4) and the augmentation of §II.
#include <gtest/gtest.h>

#include <cmath>

#include "epinet/models/linear_model.h"
#include "epinet/models/linear_plant.h"
#include "epinet/known_model/lqr.h"
#include "support/compare.h"

namespace epinet {
namespace {

using testing::CompareMatrices;

TEST(CartPole, ErratumEntryAndPaperValues) {
  const DiscretePlant d = DiscretizeEuler(CartPoleContinuous({}), 0.1);
  // A_ν(2,1): −Δt mp l b_f / den = −0.1·0.2·0.3·0.1/0.0132 = −0.0454545…
  const double den = 0.006 * 0.7 + 0.5 * 0.2 * 0.09;
  EXPECT_NEAR(den, 0.0132, 1e-15);
  EXPECT_NEAR(d.Ad(3, 2), -0.1 * 0.2 * 0.3 * 0.1 / den, 1e-15);
  EXPECT_NEAR(d.Ad(3, 2), -0.045454545454545, 1e-14);
  EXPECT_NEAR(d.Ad(2, 2), 1 - 0.1 * (0.006 + 0.2 * 0.09) * 0.1 / den, 1e-15);
  EXPECT_NEAR(d.Ad(2, 1), 0.1 * 0.04 * 9.8 * 0.09 / den, 1e-15);
  EXPECT_NEAR(d.Ad(3, 1), 0.1 * 0.2 * 9.8 * 0.3 * 0.7 / den, 1e-15);
  EXPECT_NEAR(d.Bd(2, 0), 0.1 * 0.024 / den, 1e-15);
  EXPECT_NEAR(d.Bd(3, 0), 0.1 * 0.06 / den, 1e-15);
  EXPECT_NEAR(SpectralRadius(d.Ad), 1.5565, 5e-5);  // docs/method.md §4 (1.5692 with the appendix slip)
  DiscretePlant slip = d;
  slip.Ad(3, 2) = d.Ad(2, 1);
  EXPECT_NEAR(SpectralRadius(slip.Ad), 1.5692, 5e-5);
}

TEST(CartPole, ZohUnstableEigenvalue) {
  // docs/method.md §6: the exact ZOH map of one 0.1 s period has unstable eigenvalue 1.74457.
  const DiscretePlant z = DiscretizeZoh(CartPoleContinuous({}), 0.1);
  EXPECT_NEAR(SpectralRadius(z.Ad), 1.74457, 5e-5);
}

TEST(PointMass, EulerMatchesPaper) {
  const DiscretePlant d = DiscretizeEuler(PointMassContinuous({}), 0.1);
  MatrixXd A(4, 4), B(4, 2);
  A << 1, 0, 0.1, 0, 0, 1, 0, 0.1, 0, 0, 0.975, 0, 0, 0, 0, 0.975;
  B << 0, 0, 0, 0, 0.1, 0, 0, 0.1;
  EXPECT_TRUE(CompareMatrices(d.Ad, A, 1e-16));
  EXPECT_TRUE(CompareMatrices(d.Bd, B, 1e-16));
}

TEST(Augment, BlockStructureAndLesion) {
  MatrixXd b(2, 3);
  b << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  const DiscretePlant d = DiscretizeEuler(PointMassContinuous({}), 0.1);
  const AugmentedSystem s = Augment(d, b, 0.1);
  ASSERT_EQ(s.A.rows(), 7);
  EXPECT_TRUE(CompareMatrices(s.A.topLeftCorner(4, 4), d.Ad, 0));
  EXPECT_TRUE(CompareMatrices(s.A.block(2, 4, 2, 3), 0.1 * b, 1e-17));  // B_x = Δt b
  EXPECT_TRUE(CompareMatrices(s.A.bottomRightCorner(3, 3), MatrixXd::Identity(3, 3), 0));
  EXPECT_TRUE(CompareMatrices(s.B.bottomRows(3), 0.1 * MatrixXd::Identity(3, 3), 0));
  EXPECT_EQ(s.B.topRows(4).norm(), 0.0);
  const AugmentedSystem l = Augment(d, b, 0.1, {1});
  for (int j = 0; j < 3; ++j) {
    if (j == 1)
      EXPECT_EQ(l.A.col(4 + j).head(4).norm(), 0.0);
    else
      EXPECT_TRUE(CompareMatrices(l.A.col(4 + j), s.A.col(4 + j), 0));
  }
  EXPECT_THROW(Augment(d, b, 0.1, {3}), std::invalid_argument);
}

TEST(LinearPlant, LesionZeroesExactlyTheChosenColumns) {
  MatrixXd b = MatrixXd::Constant(1, 5, 0.5);
  LinearPlant plant(DiscretizeEuler(CartPoleContinuous({}), 0.1), b, 0.1);
  const MatrixXd intact = plant.system().A;
  plant.SetLesion({0, 3});
  const MatrixXd& les = plant.system().A;
  for (int j = 0; j < 9; ++j) {
    const bool zeroed = (j == 4 || j == 7);
    if (zeroed)
      EXPECT_EQ(les.col(j).head(4).norm(), 0.0) << j;
    else
      EXPECT_TRUE(CompareMatrices(les.col(j), intact.col(j), 0)) << j;
  }
  // A lesioned unit's activity no longer moves the plant.
  VectorXd Om = VectorXd::Zero(9);
  Om(4) = 1.0;
  plant.Reset(Om);
  const VectorXd next = plant.Step(VectorXd::Zero(5));
  EXPECT_EQ(next.head(4).norm(), 0.0);
  plant.SetLesion({});
  EXPECT_TRUE(CompareMatrices(plant.system().A, intact, 0));
}

// The linearised equations for other parameters than the paper's, from an independent oracle:
// the mass matrix of the cart-pole's Lagrangian, [[M + mp, −mp l], [−mp l, J]] [p̈; θ̈] =
// [F − b_f v; mp g l θ] with J = I + mp l², solved numerically; the point mass m v̇ = F − m λ_v v.
TEST(Models, EquationsForNonDefaultParametersMatchAnOracle) {
  CartPoleParams p;
  p.mp = 0.35;
  p.l = 0.45;
  p.I = 0.011;
  p.M = 1.3;
  p.bf = 0.27;
  p.g = 9.3;
  const ContinuousPlant c = CartPoleContinuous(p);
  const double J = p.I + p.mp * p.l * p.l;
  Eigen::Matrix2d Mass;
  Mass << p.M + p.mp, -p.mp * p.l, -p.mp * p.l, J;
  // Generalised forces per unit of [θ, v, F].
  Eigen::Matrix<double, 2, 3> G;
  G << 0.0, -p.bf, 1.0, p.mp * p.g * p.l, 0.0, 0.0;
  const Eigen::Matrix<double, 2, 3> acc = Mass.partialPivLu().solve(G);
  MatrixXd Ac = MatrixXd::Zero(4, 4), Bc = MatrixXd::Zero(4, 1);
  Ac(0, 2) = Ac(1, 3) = 1.0;
  Ac(2, 1) = acc(0, 0);
  Ac(2, 2) = acc(0, 1);
  Ac(3, 1) = acc(1, 0);
  Ac(3, 2) = acc(1, 1);
  Bc(2, 0) = acc(0, 2);
  Bc(3, 0) = acc(1, 2);
  EXPECT_TRUE(CompareMatrices(c.Ac, Ac, 1e-12, true));
  EXPECT_TRUE(CompareMatrices(c.Bc, Bc, 1e-12, true));

  PointMassParams q;
  q.mass = 2.5;
  q.lambda_v = 0.4;
  const ContinuousPlant pm = PointMassContinuous(q);
  MatrixXd A = MatrixXd::Zero(4, 4), B = MatrixXd::Zero(4, 2);
  A(0, 2) = A(1, 3) = 1.0;
  A(2, 2) = A(3, 3) = -0.4;
  B(2, 0) = B(3, 1) = 1.0 / 2.5;
  EXPECT_TRUE(CompareMatrices(pm.Ac, A, 1e-15));
  EXPECT_TRUE(CompareMatrices(pm.Bc, B, 1e-15));
}

TEST(LinearPlant, StepActuatorsAppliesTheActuatorInputAndHoldsX) {
  const DiscretePlant d = DiscretizeEuler(CartPoleContinuous({}), 0.1);
  const MatrixXd b = MatrixXd::Constant(1, 3, 0.5);
  LinearPlant plant(d, b, 0.1);
  VectorXd Omega(7);
  Omega << 0.1, 0.02, -0.3, 0.4, 1.0, 2.0, 3.0;
  plant.Reset(Omega);
  const VectorXd F = VectorXd::Constant(1, 0.7);
  const VectorXd next = plant.StepActuators(F);
  const VectorXd expected = d.Ad * Omega.head(4) + d.Bd * F;
  EXPECT_LE((next.head(4) - expected).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(next.tail(3), Omega.tail(3));
  EXPECT_THROW(plant.StepActuators(VectorXd::Zero(2)), std::invalid_argument);
}

TEST(LinearPlant, SaveStateIsOmegaAndRestoresIt) {
  LinearPlant plant(DiscretizeEuler(CartPoleContinuous({}), 0.1), MatrixXd::Constant(1, 2, 0.5), 0.1);
  VectorXd Omega(6);
  Omega << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  plant.Reset(Omega);
  const std::vector<double> saved = plant.SaveState();
  EXPECT_EQ(saved, std::vector<double>(Omega.data(), Omega.data() + 6));
  plant.Step(VectorXd::Ones(2));
  plant.RestoreState(saved);
  EXPECT_EQ(plant.state(), Omega);
  EXPECT_THROW(plant.RestoreState({1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace epinet
