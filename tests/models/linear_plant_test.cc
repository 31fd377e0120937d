// LinearPlant (models/linear_plant.h): Step is A Ω + B u; with actuator limits the plant's input
// F = b x is clamped like MuJoCo's ctrlrange and the clamped steps are counted.
#include <gtest/gtest.h>

#include <limits>

#include "epinet/models/linear_plant.h"

namespace epinet {
namespace {

// A 1-D plant (m = 1: Ψ, ν) driven through one actuator by a network of two units.
LinearPlant Plant1D() {
  DiscretePlant p;
  p.Ad.resize(2, 2);
  p.Ad << 1.0, 0.1, 0.0, 0.9;
  p.Bd.resize(2, 1);
  p.Bd << 0.0, 0.1;
  Eigen::MatrixXd b(1, 2);
  b << 1.0, 0.5;
  return LinearPlant(p, b, 0.1);
}

TEST(LinearPlant, StepIsTheAugmentedMap) {
  LinearPlant plant = Plant1D();
  Eigen::VectorXd O(4), u(2);
  O << 0.1, -0.2, 3.0, 4.0;
  u << 1.0, -1.0;
  plant.Reset(O);
  const Eigen::VectorXd want = plant.system().A * O + plant.system().B * u;
  EXPECT_EQ(plant.Step(u), want);
  EXPECT_EQ(plant.limit_counts().ctrl_clamped, 0);
}

TEST(LinearPlant, ActuatorLimitsClampTheReadoutAndCountTheStep) {
  LinearPlant plant = Plant1D();
  const double inf = std::numeric_limits<double>::infinity();
  plant.SetActuatorLimits(Eigen::VectorXd::Constant(1, -inf), Eigen::VectorXd::Constant(1, 2.0));
  Eigen::VectorXd O(4), u(2);
  O << 0.1, -0.2, 3.0, 4.0;  // F = b x = 3 + 2 = 5, clamped to 2
  u << 1.0, -1.0;
  plant.Reset(O);
  const Eigen::VectorXd& next = plant.Step(u);
  EXPECT_DOUBLE_EQ(next(0), 0.1 + 0.1 * -0.2);
  EXPECT_DOUBLE_EQ(next(1), 0.9 * -0.2 + 0.1 * 2.0);
  EXPECT_DOUBLE_EQ(next(2), 3.0 + 0.1);  // the network integrates u unclamped
  EXPECT_DOUBLE_EQ(next(3), 4.0 - 0.1);
  EXPECT_EQ(plant.limit_counts().ctrl_clamped, 1);
  // Within the limits the clamped map is the augmented one.
  O << 0.1, -0.2, 1.0, 0.0;
  plant.Reset(O);
  const Eigen::VectorXd want = plant.system().A * O + plant.system().B * u;
  EXPECT_EQ(plant.Step(u), want);
  EXPECT_EQ(plant.limit_counts().ctrl_clamped, 1);
}

TEST(LinearPlant, LesionedUnitsLeaveTheClampedReadout) {
  LinearPlant plant = Plant1D();
  plant.SetActuatorLimits(Eigen::VectorXd::Constant(1, -10.0), Eigen::VectorXd::Constant(1, 10.0));
  plant.SetLesion({0});  // F = 0.5 x_2 only
  Eigen::VectorXd O(4), u = Eigen::VectorXd::Zero(2);
  O << 0.0, 0.0, 100.0, 4.0;
  plant.Reset(O);
  EXPECT_DOUBLE_EQ(plant.Step(u)(1), 0.1 * 2.0);
}

TEST(LinearPlant, BadLimitsAreRefused) {
  LinearPlant plant = Plant1D();
  EXPECT_THROW(plant.SetActuatorLimits(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2)), std::invalid_argument);
  EXPECT_THROW(plant.SetActuatorLimits(Eigen::VectorXd::Constant(1, 1.0), Eigen::VectorXd::Constant(1, 0.0)),
               std::invalid_argument);
}

}  // namespace
}  // namespace epinet
