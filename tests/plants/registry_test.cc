// The one registry of plants (plants/registry.h).
#include <gtest/gtest.h>

#include "epinet/core/math.h"
#include "epinet/plants/registry.h"

namespace epinet {
namespace {


TEST(Registry, ListsThePlantsInHelpOrder) {
  EXPECT_EQ(PlantNames(), (std::vector<std::string>{"pointmass", "cartpole", "mjcf"}));
}

TEST(Registry, FindsAPlantByItsName) {
  for (const PlantSpec* p : Plants()) EXPECT_EQ(&FindPlant(p->name()), p);
}

TEST(Registry, AnUnknownNameNamesTheChoices) {
  try {
    FindPlant("pendulum");
    FAIL() << "found";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "unknown plant \"pendulum\" (expected one of pointmass, cartpole, mjcf)");
  }
}

TEST(Registry, ThePapersPlantsAreThePointMassAndTheCartPole) {
  std::vector<std::string> names;
  for (const PlantSpec* p : PaperPlants()) names.push_back(p->name());
  EXPECT_EQ(names, (std::vector<std::string>{"pointmass", "cartpole"}));
}

TEST(Registry, ExactlyOnePlantTakesAnyModelAndItIsNotAPaperPlant) {
  int count = 0;
  for (const PlantSpec* p : Plants()) count += p->takes_any_model();
  EXPECT_EQ(count, 1);
  EXPECT_STREQ(AnyModelPlant().name(), "mjcf");
  EXPECT_FALSE(AnyModelPlant().paper_plant());
  EXPECT_FALSE(AnyModelPlant().has_linear_model());
}

TEST(Registry, TheStudiesDefaultToTheFirstPaperPlantWhoseGapSweeps) {
  EXPECT_STREQ(DefaultStudyPlant().name(), "cartpole");
  EXPECT_TRUE(DefaultStudyPlant().Gap().sweep);
}

TEST(Registry, EveryPlantDescribesItselfAndItsDefaults) {
  for (const PlantSpec* p : Plants()) {
    EXPECT_GT(std::string(p->description()).size(), 10u) << p->name();
    EXPECT_FALSE(p->DefaultsHelp().empty()) << p->name();
  }
}

TEST(Registry, OnlyTheCartPoleHasANominalDesignAndAnUnstableOpenLoop) {
  for (const PlantSpec* p : Plants()) {
    const bool cartpole = std::string(p->name()) == "cartpole";
    EXPECT_EQ(p->has_nominal_W0(), cartpole) << p->name();
    EXPECT_EQ(p->open_loop_unstable(), cartpole) << p->name();
  }
}


// The region-of-attraction study's return rule: the generic plant's default (every mapped hinge
// within 0.5°, every slide within 5 mm) and the cart-pole's final |θ| ≤ 0.5° of the gap study.
TEST(Registry, GenericReturnRuleHoldsEveryMappedJointNearTheOperatingPoint) {
  Settings s;
  s.joint_count = 2;
  s.joint_is_hinge = {0, 1};
  Eigen::VectorXd O = Eigen::VectorXd::Zero(4);
  O << 0.004, 0.4 * kDeg, 1.0, 1.0;  // velocities do not count
  EXPECT_TRUE(AnyModelPlant().Returned(s, O));
  O(1) = 0.6 * kDeg;
  EXPECT_FALSE(AnyModelPlant().Returned(s, O));
  O(1) = -0.4 * kDeg;
  O(0) = -0.006;
  EXPECT_FALSE(AnyModelPlant().Returned(s, O));
}

TEST(Registry, CartPoleReturnsWithinHalfADegree) {
  Settings s;
  Eigen::VectorXd O = Eigen::VectorXd::Zero(6);
  O << 0.3, 0.49 * kDeg, 0.1, 0.1, 5.0, 5.0;
  EXPECT_TRUE(FindPlant("cartpole").Returned(s, O));
  O(1) = -0.51 * kDeg;
  EXPECT_FALSE(FindPlant("cartpole").Returned(s, O));
}

}  // namespace
}  // namespace epinet
