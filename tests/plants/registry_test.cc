// The one registry of plants (plants/registry.h).
#include <gtest/gtest.h>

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


}  // namespace
}  // namespace epinet
