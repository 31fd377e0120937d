// What the generic plant derives from its model (plants/mjcf_defaults.h): the PBH test and the
// joints that can leave the state, the control period from the fastest unstable mode, and the
// exploration variance from the discounted closed-loop response.
#include "epinet/plants/mjcf_defaults.h"

#include <gtest/gtest.h>

#include <cmath>

#include "epinet/core/error.h"
#include "epinet/known_model/lqr.h"
#include "epinet/mujoco/linearize.h"
#include "support/mujoco_fixture.h"

namespace epinet {
namespace {

// Two joints: an actuated inverted pendulum (rate λ = 10 1/s) and a damped one (−2 1/s) that
// the input does not reach (unless drive_second); `coupling` lets the second's angle act on the
// first's acceleration.
ContinuousPlant TwoJoints(double coupling = 0.0, double drive_second = 0.0) {
  ContinuousPlant c;
  c.Ac = Eigen::MatrixXd::Zero(4, 4);  // [q1, q2, v1, v2]
  c.Ac(0, 2) = 1;
  c.Ac(1, 3) = 1;
  c.Ac(2, 0) = 100;  // λ² = 100
  c.Ac(2, 1) = coupling;
  c.Ac(3, 1) = -4;
  c.Ac(3, 3) = -4;  // λ = −2 (double)
  c.Bc = Eigen::MatrixXd::Zero(4, 1);
  c.Bc(2, 0) = 1;
  c.Bc(3, 0) = drive_second;
  return c;
}

TEST(ReachableJoints, ControllablePlantPasses) {
  EXPECT_TRUE(CheckReachable(TwoJoints(0.0, 1.0)).ok());
}

// The second joint's modes (λ = −2, repeated) are uncontrollable and separate exactly.
TEST(ReachableJoints, DecoupledUnactuatedJointIsNamedAndSeparable) {
  const ReachCheck r = CheckReachable(TwoJoints());
  ASSERT_FALSE(r.ok());
  for (const UncontrollableMode& mode : r.modes) {
    EXPECT_NEAR(mode.lambda.real(), -2.0, 1e-6);
    EXPECT_EQ(mode.joints, std::vector<int>{1});
  }
  EXPECT_EQ(r.separable, std::vector<int>{1});
}

// Acting on the first joint does not change that: nothing drives the second, so started at the
// operating point it stays there and leaving it out is exact.
TEST(ReachableJoints, UndrivenJointActingOnTheRestStillSeparates) {
  const ReachCheck r = CheckReachable(TwoJoints(3.0));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.separable, std::vector<int>{1});
}

// Two identical pendulums on one input: their difference is uncontrollable and lives on both, so
// neither can leave the state.
TEST(ReachableJoints, SymmetricModeNamesBothJoints) {
  ContinuousPlant c = TwoJoints(0.0, 1.0);
  c.Ac(3, 1) = 100;
  c.Ac(3, 3) = 0;
  const ReachCheck r = CheckReachable(c);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.modes[0].joints, (std::vector<int>{0, 1}));
  EXPECT_TRUE(r.separable.empty());
}

// λ = 10 1/s, timestep 0.01 s: exp(10 dt) ≤ 1.5 allows dt ≤ ln 1.5 / 10 = 0.0405 s, i.e. 4 steps.
TEST(ControlPeriod, FastestUnstableModeSetsTheWholeNumberOfTimesteps) {
  const PeriodChoice p = ChooseControlPeriod(TwoJoints(), 0.01);
  EXPECT_NEAR(p.rate, 10.0, 1e-9);
  EXPECT_DOUBLE_EQ(p.dt, 0.04);
  EXPECT_NEAR(p.growth, std::exp(0.4), 1e-9);
  EXPECT_LE(p.growth, kMaxPeriodGrowth);
  EXPECT_GT(std::exp(10.0 * 0.05), kMaxPeriodGrowth);  // one more timestep would exceed it
}

TEST(ControlPeriod, StablePlantKeepsTheDefault) {
  ContinuousPlant c = TwoJoints();
  c.Ac(2, 0) = -100;
  const PeriodChoice p = ChooseControlPeriod(c, 0.01);
  EXPECT_EQ(p.dt, kDefaultDt);
  EXPECT_NE(p.reason.find("no unstable mode"), std::string::npos) << p.reason;
}

// A timestep that alone grows by more than 1.5 is refused, naming the timestep that would do.
TEST(ControlPeriod, TooLongTimestepIsRefusedWithTheOneThatWouldDo) {
  try {
    ChooseControlPeriod(TwoJoints(), 0.05);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("timestep of at most 0.0405 s"), std::string::npos) << e.what();
  }
}

class Exploration : public mjtest::MujocoTest {};

// The identity the variance is chosen by: σ² Σ_ii = s_i² at the binding joint, ≤ elsewhere (Σ
// the discounted closed-loop response to unit noise under the linearisation's optimum).
TEST_F(Exploration, BindingJointMovesByItsSpread) {
  const MjModelPtr m = LoadMujocoModel(mjtest::TestDataPath("mjcf/held_arm.xml"));
  const JointMapping map = ResolveMapping(m.get(), {}, {});
  const OperatingPoint op = FindEquilibrium(m.get(), StartingPoint(m.get(), ""), map.actuators);
  const double dt = 0.1, gamma = 0.99;
  const DiscretePlant d = LinearizeDiscrete(m.get(), map, dt, kLinearizeEps, &op);
  Eigen::MatrixXd b(2, 3);
  b << 0.2, 0.5, 0.9, 0.7, 0.1, 0.4;
  const int ns = 2 * 2 + 3;
  const Eigen::MatrixXd Q = Eigen::VectorXd::Constant(ns, 2.0).asDiagonal(), R = 2 * Eigen::MatrixXd::Identity(3, 3);
  const std::vector<double> spread = {1e-6, 3e-6};
  const ExplorationChoice e = ChooseExploration(d, b, dt, Q, R, gamma, spread, m.get(), map, op);
  const AugmentedSystem sys = Augment(d, b, dt);
  const Eigen::MatrixXd W = DiscountedDare(sys.A, sys.B, Q, R, gamma).W;
  const Eigen::MatrixXd Acl = sys.A + sys.B * W;
  // Σ by summing the series (the oracle), not by the Stein solver the code uses.
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(ns, ns), M = Eigen::MatrixXd::Identity(ns, ns);
  for (int k = 0; k < 20000; ++k, M = std::sqrt(gamma) * Acl * M) S += M * sys.B * sys.B.transpose() * M.transpose();
  const double r0 = e.sigma2 * S(0, 0) / (spread[0] * spread[0]), r1 = e.sigma2 * S(1, 1) / (spread[1] * spread[1]);
  EXPECT_NEAR(std::max(r0, r1), 1.0, 1e-9);
  EXPECT_LE(std::min(r0, r1), 1.0);
  EXPECT_NE(e.reason.find(r0 > r1 ? "\"shoulder\"" : "\"elbow\""), std::string::npos) << e.reason;
}

}  // namespace
}  // namespace epinet
