// Joint and actuator mapping (mujoco/model.h): objects without a name by the index the model
// listing prints ("#k").
#include "epinet/mujoco/model.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "epinet/core/error.h"
#include "support/mujoco_fixture.h"

namespace epinet {
namespace {

class ModelMapping : public mjtest::MujocoTest {
 protected:
  void SetUp() override {
    MujocoTest::SetUp();
    const std::filesystem::path p = std::filesystem::temp_directory_path() / "epinet_unnamed_joints.xml";
    std::ofstream(p) << R"(<mujoco><worldbody><body><joint type="slide" axis="1 0 0"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/><body><joint type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0.5" mass="1" diaginertia="1 1 1"/><body><joint name="#0" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0.5" mass="1" diaginertia="1 1 1"/></body></body></body></worldbody>
        <actuator><motor joint="#0"/><motor name="named" joint="#0"/></actuator></mujoco>)";
    model_ = LoadMujocoModel(p.string());
    std::filesystem::remove(p);
  }
  MjModelPtr model_;
};

TEST_F(ModelMapping, UnnamedObjectsByTheirPrintedIndex) {
  const JointMapping map = ResolveMapping(model_.get(), {"#1"}, {"#0"});
  ASSERT_EQ(map.joints, std::vector<int>{1});
  EXPECT_EQ(map.joint_names, std::vector<std::string>{"#1"});
  EXPECT_EQ(map.actuators, std::vector<int>{0});
  EXPECT_EQ(map.actuator_names, std::vector<std::string>{"#0"});
}

// A joint really named "#0" (here joint 2) wins over the index.
TEST_F(ModelMapping, ARealNameWinsOverAnIndex) {
  EXPECT_EQ(ResolveMapping(model_.get(), {"#0"}, {}).joints, std::vector<int>{2});
}

TEST_F(ModelMapping, IndexOutOfRangeOrMalformedIsRefused) {
  EXPECT_THROW(ResolveMapping(model_.get(), {"#3"}, {}), ConfigError);
  EXPECT_THROW(ResolveMapping(model_.get(), {"#1x"}, {}), ConfigError);
  EXPECT_THROW(ResolveMapping(model_.get(), {"#"}, {}), ConfigError);
  EXPECT_THROW(ResolveMapping(model_.get(), {}, {"#2"}), ConfigError);
  EXPECT_THROW(ResolveMapping(model_.get(), {"#1", "#1"}, {}), ConfigError);
}

}  // namespace
}  // namespace epinet
