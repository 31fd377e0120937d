// Config → Settings once (plants/resolve.h): defaults through the plant's spec, the common
// checks, and the refusal of keys the resolved plant and backend do not use.
#include <gtest/gtest.h>

#include <filesystem>

#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"
#include "support/compare.h"
#include "support/paper_problem.h"

namespace epinet {
namespace {

using testing::CompareMatrices;
using testing::Resolved;

TEST(Resolve, DefaultsAreThePapersValues) {
  const Settings s = Resolve(Config{});
  EXPECT_EQ(s.n, 10);
  EXPECT_EQ(s.dt, 0.1);
  EXPECT_EQ(s.gamma, 0.99);
  EXPECT_EQ(s.sigma2, 0.01);
  EXPECT_EQ(s.T, 500);
  EXPECT_EQ(s.W0, InitialPolicy::kZero);
  EXPECT_EQ(s.pointmass.lambda_v, 0.25);
  Config cc;
  cc.Set("plant", "cartpole");
  const Settings c = Resolve(cc);
  EXPECT_EQ(c.T, 400);
  EXPECT_EQ(c.W0, InitialPolicy::kNominal);
  EXPECT_EQ(c.cartpole.I, 0.006);
  EXPECT_EQ(c.theta0_max_deg, 10.0);
}

// Every plant's settings pass the same checks once their defaults are filled in: the generic
// MJCF plant (its mapping counted from its model) is refused the same bad values as
// the presets — an oversized regression, a reuse batch below p, a repeated lesion unit.
TEST(Resolve, TheMjcfPlantPassesTheCommonChecks) {
  auto mjcf_error = [](json j) -> std::string {
    Config c = ConfigFromJson(j);
    c.Set("plant", "mjcf");
    c.Set("model", std::string(EPINET_SOURCE_DIR) + "/tests/data/mjcf/rk4_pendulum.xml");  // one hinge, one motor
    try {
      Resolve(c);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(mjcf_error(json::object()), "");
  EXPECT_NE(mjcf_error({{"n", 200}, {"T", 81810}}).find("GB"), std::string::npos);
  EXPECT_NE(mjcf_error({{"strategy", "reuse"}, {"episode_length", 10}}).find("batch × episode_length"), std::string::npos);
  EXPECT_NE(mjcf_error({{"lesion", {{"units", {1, 1}}}}}).find("listed twice"), std::string::npos);
  EXPECT_NE(mjcf_error({{"T", 10}}).find("(n = 10, m = 1): the regression would be under-determined"), std::string::npos);
  EXPECT_NE(mjcf_error({{"W0", "nominal"}}).find("W0 \"nominal\" is not defined for plant \"mjcf\" (it is for: cartpole)"),
            std::string::npos);
}

std::string ErrorOf(const Config& c) {
  try {
    Resolve(c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

struct UnusedKeyCase {
  const char* plant;
  const char* backend;
  const char* key;
  nlohmann::json value;
};

class UnusedKeys : public ::testing::TestWithParam<UnusedKeyCase> {};

// A key the resolved plant and backend do not use is refused, naming the key, the plant and the
// backend (a silently ignored key would be a run the user did not ask for).
TEST_P(UnusedKeys, AreRefusedNamingKeyPlantAndBackend) {
  const UnusedKeyCase& k = GetParam();
  Config c;
  c.Set("plant", k.plant);
  c.Set("backend", k.backend);
  c.Set(k.key, k.value);
  const std::string expected = std::string("config key \"") + k.key + "\" is not used by plant \"" + k.plant +
                               "\" on the " + k.backend + " backend";
  EXPECT_NE(ErrorOf(c).find(expected), std::string::npos) << ErrorOf(c);
}

TEST_P(UnusedKeys, AreAcceptedWhenAStudyRereadsAConfig) {
  const UnusedKeyCase& k = GetParam();
  Config c;
  c.Set("plant", k.plant);
  c.Set("backend", k.backend);
  c.Set(k.key, k.value);
  ResolveOptions o;
  o.allow_unused_keys = true;
  EXPECT_NO_THROW(Resolve(c, o));
}

INSTANTIATE_TEST_SUITE_P(Plants, UnusedKeys,
                         ::testing::Values(UnusedKeyCase{"cartpole", "linear", "target", {2.0, 0.0}},
                                           UnusedKeyCase{"cartpole", "linear", "fall_angle", 30.0},
                                           UnusedKeyCase{"pointmass", "linear", "physics.mp", 0.2},
                                           UnusedKeyCase{"pointmass", "mujoco", "fall_angle", 30.0},
                                           UnusedKeyCase{"pointmass", "linear", "theta0_max", 2.0}));

TEST(Resolve, KeysThePlantUsesAreAccepted) {
  Config c;
  c.Set("plant", "cartpole");
  c.Set("backend", "mujoco");
  c.Set("fall_angle", 30.0);
  EXPECT_EQ(ErrorOf(c), "");
}

// A model named relative to the working directory is recorded absolute (config.json, and a
// policy read back from another directory, find it); an absolute one is kept as given.
TEST(ModelRules, ARelativeModelPathIsRecordedAbsolute) {
  namespace fs = std::filesystem;
  const fs::path shipped = fs::path(EPINET_SOURCE_DIR) / "models" / "cartpole.xml";
  Config c;
  c.Set("plant", "cartpole");
  c.Set("backend", "mujoco");
  c.Set("model", fs::relative(shipped).string());
  ASSERT_TRUE(fs::path(c.values.model).is_relative());
  const Settings s = Resolve(c);
  EXPECT_TRUE(fs::path(s.model).is_absolute());
  EXPECT_TRUE(fs::equivalent(s.model, shipped));
  c.Set("model", shipped.string());
  EXPECT_EQ(Resolve(c).model, shipped.string());
}

TEST(ModelRules, AModelWithoutAPlantIsTheAnyModelPlantOnMujoco) {
  Config c;
  c.Set("model", std::string(EPINET_SOURCE_DIR) + "/tests/data/mjcf/rk4_pendulum.xml");
  ApplyModelRules(c, true);
  EXPECT_EQ(c.values.plant, AnyModelPlant().name());
  EXPECT_EQ(c.values.backend, BackendKind::kMujoco);
}

TEST(ModelRules, ANamedPlantKeepsItsName) {
  Config c;
  c.Set("plant", "cartpole");
  c.Set("backend", "mujoco");
  c.Set("model", std::string(EPINET_SOURCE_DIR) + "/tests/data/cartpole_variant.xml");
  ApplyModelRules(c, true);
  EXPECT_EQ(c.values.plant, "cartpole");
}

TEST(ModelRules, AModelOnTheLinearBackendIsRefused) {
  Config c;
  c.Set("plant", "cartpole");
  c.Set("model", std::string(EPINET_SOURCE_DIR) + "/tests/data/cartpole_variant.xml");
  EXPECT_THROW(ApplyModelRules(c, false), ConfigError);
}


}  // namespace
}  // namespace epinet
