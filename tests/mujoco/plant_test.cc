// MujocoPlant behind the Plant interface (docs/method.md §6): coordinates, the C++-held network,
// the readout with lesions and ctrlrange, substep observers and episode recording.
#include <gtest/gtest.h>

#include <cmath>

#include "epinet/models/linear_model.h"
#include "epinet/mujoco/linearize.h"
#include "epinet/mujoco/plant.h"
#include "support/mujoco_fixture.h"

namespace epinet {
namespace {

using mjtest::MatricesNear;
using mjtest::ModelPath;
using mjtest::MujocoTest;

class MujocoPlantTest : public MujocoTest {
 protected:
  MujocoPlant Make(const std::string& plant, int n, Eigen::VectorXd origin = {}) {
    model_ = LoadMujocoModel(ModelPath(plant + ".xml"));
    map_ = ResolveMapping(model_.get(), {}, {}, 2, plant == "cartpole" ? 1 : 2);
    b_ = Eigen::MatrixXd::Zero(map_.a(), n);
    for (int i = 0; i < map_.a(); ++i)
      for (int j = 0; j < n; ++j) b_(i, j) = 0.1 + 0.05 * (i + 2 * j);
    return MujocoPlant(model_, map_, b_, 0.1, origin);
  }
  MjModelPtr model_;
  JointMapping map_;
  Eigen::MatrixXd b_;
};

TEST_F(MujocoPlantTest, PointMassIsTheAugmentedLinearMapExactly) {
  // The point mass is linear: one MuJoCo control step equals Augment(MuJoCo's discrete map).
  const Eigen::Vector2d target(1.0, 0.0);
  MujocoPlant plant = Make("pointmass", 3, target);
  const DiscretePlant D = LinearizeDiscrete(model_.get(), map_, 0.1);
  const AugmentedSystem sys = Augment(D, b_, 0.1);
  Eigen::VectorXd Omega(7);
  Omega << -1.0, 0.2, 0.3, -0.1, 0.5, -0.4, 0.8;
  plant.Reset(Omega);
  EXPECT_NEAR(plant.data()->qpos[0], 0.0, 1e-15);  // Ψ = p − p_T
  Eigen::VectorXd u(3);
  u << 0.3, -1.0, 2.0;
  for (int t = 0; t < 5; ++t) {
    const Eigen::VectorXd expected = sys.A * Omega + sys.B * u;
    Omega = plant.Step(u);
    EXPECT_TRUE(MatricesNear(Omega, expected, 1e-9)) << "t = " << t;
  }
  EXPECT_NEAR(plant.data()->time, 0.5, 1e-12);
}

TEST_F(MujocoPlantTest, CartPoleSmallStepsFollowTheLinearisation) {
  MujocoPlant plant = Make("cartpole", 2);
  const AugmentedSystem sys = Augment(LinearizeDiscrete(model_.get(), map_, 0.1), b_, 0.1);
  Eigen::VectorXd Omega(6);
  Omega << 1e-4, 2e-4, -1e-4, 3e-4, 1e-3, -2e-3;
  plant.Reset(Omega);
  const Eigen::Vector2d u(1e-3, 2e-3);
  const Eigen::VectorXd next = plant.Step(u);
  // Remainder of the linearisation: O(|Ω|²) ≈ 1e-7 relative at |Ω| ~ 1e-3.
  const Eigen::VectorXd lin = sys.A * Omega + sys.B * u;
  EXPECT_LT((next - lin).norm(), 1e-6 * lin.norm());
  // A large angle is far from linear (the gap the study measures).
  Omega.setZero();
  Omega(1) = 0.5;
  plant.Reset(Omega);
  Eigen::VectorXd big = Omega;
  for (int t = 0; t < 5; ++t) big = plant.Step(Eigen::Vector2d::Zero());
  Eigen::VectorXd lin_big = Omega;
  for (int t = 0; t < 5; ++t) lin_big = sys.A * lin_big;
  EXPECT_GT(std::abs(big(1) - lin_big(1)), 0.05);
}

TEST_F(MujocoPlantTest, NetworkIsIntegratedInCppAndDrivesCtrl) {
  MujocoPlant plant = Make("cartpole", 3);
  Eigen::VectorXd Omega = Eigen::VectorXd::Zero(7);
  Omega.tail(3) << 1.0, 2.0, 3.0;
  plant.Reset(Omega);
  const Eigen::Vector3d u(0.5, -1.0, 4.0);
  const Eigen::VectorXd next = plant.Step(u);
  EXPECT_TRUE(MatricesNear(next.tail(3), Omega.tail(3) + 0.1 * u, 1e-15));  // x⁺ = x + Δt u
  EXPECT_NEAR(plant.data()->ctrl[0], (b_ * Omega.tail(3))(0), 1e-15);       // ctrl = b x_t
  plant.SetLesion({1, 2});
  plant.Reset(Omega);
  plant.Step(u);
  EXPECT_NEAR(plant.data()->ctrl[0], b_(0, 0) * 1.0, 1e-15);
  EXPECT_THROW(plant.Step(Eigen::Vector2d::Zero()), std::invalid_argument);
  EXPECT_THROW(plant.Reset(Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

TEST_F(MujocoPlantTest, CtrlRangeIsRespected) {
  Make("cartpole", 1);
  mjModel* limited = mj_copyModel(nullptr, model_.get());
  limited->actuator_ctrllimited[0] = 1;
  limited->actuator_ctrlrange[0] = -0.25;
  limited->actuator_ctrlrange[1] = 0.25;
  MjModelPtr ptr(limited, [](const mjModel* p) { mj_deleteModel(const_cast<mjModel*>(p)); });
  MujocoPlant plant(ptr, map_, Eigen::MatrixXd::Constant(1, 1, 1.0), 0.1);
  Eigen::VectorXd Omega = Eigen::VectorXd::Zero(5);
  Omega(4) = 10.0;
  plant.Reset(Omega);
  plant.Step(Eigen::VectorXd::Zero(1));
  EXPECT_EQ(plant.data()->ctrl[0], 0.25);
  Omega(4) = -10.0;
  plant.Reset(Omega);
  plant.Step(Eigen::VectorXd::Zero(1));
  EXPECT_EQ(plant.data()->ctrl[0], -0.25);
}

TEST_F(MujocoPlantTest, ObserverSeesEverySubstep) {
  MujocoPlant plant = Make("cartpole", 2);
  int calls = 0;
  double last_time = 0.0;
  plant.SetSubstepObserver([&](const mjModel*, const mjData* d, const Eigen::VectorXd& x) {
    ++calls;
    EXPECT_GT(d->time, last_time);
    last_time = d->time;
    EXPECT_EQ(x.size(), 2);
  });
  plant.Reset(Eigen::VectorXd::Zero(6));
  plant.Step(Eigen::Vector2d::Zero());
  plant.Step(Eigen::Vector2d::Zero());
  EXPECT_EQ(calls, 2 * plant.substeps());
  EXPECT_EQ(plant.substeps(), 50);
}

TEST_F(MujocoPlantTest, RecordsFramesAtTheRequestedRateOfSimulatedTime) {
  MujocoPlant plant = Make("cartpole", 2);
  Eigen::VectorXd Omega0 = Eigen::VectorXd::Zero(6);
  Omega0(1) = 0.05;
  const Eigen::MatrixXd W = Eigen::MatrixXd::Zero(2, 6);
  ClosedLoopOptions steps;
  steps.steps = 20;  // 2 s
  RecordedEpisode header;
  header.title = "test";
  header.k = 3;
  const RecordedEpisode ep = RecordClosedLoop(plant, W, Omega0, steps, 30.0, header);
  ASSERT_EQ(ep.frames.size(), 61u);  // t = 0, 1/30, …, 2
  EXPECT_EQ(ep.title, "test");
  EXPECT_EQ(ep.k, 3);
  for (size_t i = 0; i < ep.frames.size(); ++i) {
    EXPECT_NEAR(ep.frames[i].time, i / 30.0, 0.5 * model_->opt.timestep + 1e-12) << i;
    EXPECT_EQ(ep.frames[i].qpos.size(), model_->nq);
    EXPECT_EQ(ep.frames[i].x.size(), 2);
  }
  EXPECT_NEAR(ep.frames[0].qpos(1), 0.05, 1e-15);
  EXPECT_GT(ep.frames.back().qpos(1), 0.5);  // uncontrolled: the pole falls
  EXPECT_FALSE(plant.substep_observer());     // restored
  EXPECT_THROW(RecordClosedLoop(plant, W, Omega0, steps, 0.0), std::invalid_argument);
}

TEST_F(MujocoPlantTest, UnstableSimulationReadsAsNaN) {
  // A huge readout makes MuJoCo's state blow up; MuJoCo would silently reset its data, the
  // plant reports NaN instead (the learner's "diverged").
  MujocoPlant plant = Make("pointmass", 1);
  static int warnings = 0;  // this test provokes MuJoCo's instability warning on purpose
  mju_user_warning = [](const char*) { ++warnings; };
  Eigen::VectorXd Omega = Eigen::VectorXd::Zero(5);
  Omega(4) = 1e300;
  plant.Reset(Omega);
  const Eigen::VectorXd& next = plant.Step(Eigen::VectorXd::Zero(1));
  EXPECT_FALSE(next.allFinite());
  EXPECT_EQ(warnings, 1);
}

TEST_F(MujocoPlantTest, StepActuatorsIsTheStepWithCtrlEqualToBx) {
  MujocoPlant net = Make("cartpole", 3);
  MujocoPlant act(model_, map_, b_, 0.1);
  Eigen::VectorXd Omega = Eigen::VectorXd::Zero(7);
  Omega << 0.01, 0.03, -0.2, 0.1, 0.5, -0.3, 0.2;
  net.Reset(Omega);
  act.Reset(Omega);
  const Eigen::VectorXd after_net = net.Step(Eigen::Vector3d::Zero());
  const Eigen::VectorXd after_act = act.StepActuators(b_ * Omega.tail(3));
  EXPECT_TRUE(MatricesNear(after_act, after_net, 0.0));  // the same period, x unchanged in both
  EXPECT_THROW(act.StepActuators(Eigen::Vector2d::Zero()), std::invalid_argument);
}

TEST_F(MujocoPlantTest, RestoredStateContinuesBitForBit) {
  MujocoPlant a = Make("cartpole", 2);
  MujocoPlant b(model_, map_, b_, 0.1);
  Eigen::VectorXd Omega = Eigen::VectorXd::Zero(6);
  Omega << 0.0, 0.05, 0.0, 0.0, 0.3, -0.1;
  a.Reset(Omega);
  for (int t = 0; t < 5; ++t) a.Step(Eigen::Vector2d(0.2, -0.1));
  b.RestoreState(a.SaveState());
  EXPECT_EQ(b.data()->time, a.data()->time);
  for (int t = 0; t < 5; ++t) {
    const Eigen::VectorXd next_a = a.Step(Eigen::Vector2d(-0.3, 0.4));
    EXPECT_TRUE(MatricesNear(b.Step(Eigen::Vector2d(-0.3, 0.4)), next_a, 0.0));
  }
  EXPECT_THROW(b.RestoreState({1.0, 2.0}), std::invalid_argument);
}

}  // namespace
}  // namespace epinet
