// The operating point of a generic model (mujoco/operating_point.h): pose and least-norm holding
// control against analytic equilibria under tilted gravity, gravity on a stretched-out arm and a
// spring; the violated constraint named when no equilibrium exists.
#include "epinet/mujoco/operating_point.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "epinet/core/error.h"
#include "support/mujoco_fixture.h"

namespace epinet {
namespace {

using mjtest::MujocoTest;
using mjtest::TestDataPath;

class OperatingPointTest : public MujocoTest {};

MjModelPtr Load(const std::string& name) { return LoadMujocoModel(TestDataPath("mjcf/" + name + ".xml")); }

// A model from MJCF text (a file in the test's temporary directory).
MjModelPtr FromXml(const std::string& name, const std::string& xml) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / ("epinet_op_" + name + ".xml");
  std::ofstream(p) << xml;
  MjModelPtr m = LoadMujocoModel(p.string());
  std::filesystem::remove(p);
  return m;
}

// A mass on a vertical slide with a spring (stiffness 100, springref 0) under g = 10, driven by
// a motor of gear 1 (ctrlrange as given).
std::string SpringMass(const std::string& motor_extra = "", const std::string& joint_extra = "") {
  return R"(<mujoco><option timestep="0.01" gravity="0 0 -10"/><worldbody><body name="mass">
      <joint name="spring" type="slide" axis="0 0 1" stiffness="100" damping="1" )" +
         joint_extra + R"(/><inertial pos="0 0 0" mass="0.5" diaginertia="0.01 0.01 0.01"/></body></worldbody>
      <actuator><motor name="push" joint="spring" gear="1" )" +
         motor_extra + "/></actuator></mujoco>";
}

// Poles lean along the tilted gravity, the motor holds the cart against it, the cart stays put.
TEST_F(OperatingPointTest, TiltedGravityLeansThePolesAndTheMotorHoldsTheCart) {
  const MjModelPtr m = Load("tilted_double_pole");
  const OperatingPoint op = FindEquilibrium(m.get(), StartingPoint(m.get(), ""), {0});
  EXPECT_FALSE(op.was_equilibrium());
  EXPECT_LE(op.qacc_residual, kEquilibriumTol);
  EXPECT_NEAR(op.qpos(0), 0.0, 1e-15);
  EXPECT_NEAR(op.qpos(1), -std::atan(1e-5 / 9.81), 1e-12);
  EXPECT_NEAR(op.qpos(2), 0.0, 1e-12);
  EXPECT_NEAR(op.ctrl(0), -1.2e-5 / 500, 1e-14);
}

// Where the actuators reach every dof the pose stays exactly where it was given; the holding
// control is the gravity torque over the gear.
TEST_F(OperatingPointTest, FullyActuatedArmIsHeldWhereItIs) {
  const MjModelPtr m = Load("held_arm");
  const OperatingPoint op = FindEquilibrium(m.get(), StartingPoint(m.get(), ""), {0, 1});
  EXPECT_EQ(op.qpos(0), 0.0);
  EXPECT_EQ(op.qpos(1), 0.0);
  EXPECT_NEAR(op.ctrl(0), -9.81 * 0.525 / 2, 1e-9);
  EXPECT_NEAR(op.ctrl(1), -9.81 * 0.075 / 2, 1e-9);
  EXPECT_LE(op.qacc_residual, kEquilibriumTol);
}

// Without holding actuators the pose settles where the spring carries the weight, x* = −m g / k.
TEST_F(OperatingPointTest, SpringCarriesTheWeightWithoutHoldingActuators) {
  const MjModelPtr m = FromXml("spring", SpringMass());
  const OperatingPoint op = FindEquilibrium(m.get(), StartingPoint(m.get(), ""), {});
  EXPECT_NEAR(op.qpos(0), -0.5 * 10 / 100, 1e-11);
  EXPECT_EQ(op.ctrl(0), 0.0);
}

// With the motor free to hold, the least change is none of the pose: ctrl* = m g.
TEST_F(OperatingPointTest, MotorHoldsTheSpringMassAtItsGivenPose) {
  const MjModelPtr m = FromXml("spring_held", SpringMass());
  const OperatingPoint op = FindEquilibrium(m.get(), StartingPoint(m.get(), ""), {0});
  EXPECT_EQ(op.qpos(0), 0.0);
  EXPECT_NEAR(op.ctrl(0), 5.0, 1e-9);
  EXPECT_NEAR(op.ctrl_change, 5.0, 1e-9);
}

std::string Message(const mjModel* m, const std::vector<int>& holding) {
  try {
    FindEquilibrium(m, StartingPoint(m, ""), holding);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST_F(OperatingPointTest, HoldingControlOutsideCtrlrangeNamesTheActuator) {
  const MjModelPtr m = FromXml("weak", SpringMass(R"(ctrllimited="true" ctrlrange="-1 1")"));
  const std::string msg = Message(m.get(), {0});
  EXPECT_NE(msg.find("actuator \"push\""), std::string::npos) << msg;
  EXPECT_NE(msg.find("ctrlrange [-1, 1]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("ctrl = 5 "), std::string::npos) << msg;
}

// The spring's equilibrium (−0.05) lies beyond the range: the search ends where the limit holds it.
TEST_F(OperatingPointTest, EquilibriumOutsideTheJointRangeNamesTheJoint) {
  const MjModelPtr m = FromXml("short", SpringMass("", R"(limited="true" range="-0.02 0.02")"));
  const std::string msg = Message(m.get(), {});
  EXPECT_NE(msg.find("joint \"spring\" at -0.02"), std::string::npos) << msg;
  EXPECT_NE(msg.find("outside its range [-0.02, 0.02]"), std::string::npos) << msg;
}

// A load on a dof that neither the pose nor a holding actuator can cancel: the cart of the
// tilted model without its motor.
TEST_F(OperatingPointTest, UnheldLoadNamesTheJointItAccelerates) {
  const MjModelPtr m = Load("tilted_double_pole");
  const std::string msg = Message(m.get(), {});
  EXPECT_NE(msg.find("joint \"slider\""), std::string::npos) << msg;
  EXPECT_NE(msg.find("no actuator may hold the pose"), std::string::npos) << msg;
}

}  // namespace
}  // namespace epinet
