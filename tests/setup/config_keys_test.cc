// The key table (setup/config_keys.h): JSON → Config and back, every bad value named.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "epinet/plants/resolve.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"
#include "epinet/core/io.h"
#include "support/compare.h"

namespace epinet {
namespace {

std::string ErrorOf(const json& j) {
  try {
    Resolve(ConfigFromJson(j));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, JsonRoundTripIsExact) {
  Config s;
  s.Set("plant", "cartpole");
  s.Set("n", 6);
  s.Set("gamma", 0.95);
  s.Set("sigma2", 0.123456789012345);
  s.Set("seed", 987654321);
  s.Set("lesion", LesionJson(LesionSchedule{{1, 4}, 0, true}));
  s.Set("W0", MatrixToJson(Eigen::MatrixXd::Random(6, 10)));
  s.Set("solver", ToString(LstsqSolver::kColPivQR));
  const json j = SettingsToJson(Resolve(s));
  Config back = ConfigFromJson(json::parse(j.dump()));
  EXPECT_EQ(SettingsToJson(Resolve(back)), j);
  EXPECT_TRUE(testing::CompareMatrices(back.values.W0_matrix, s.values.W0_matrix, 0));
  ASSERT_TRUE(back.values.lesion.has_value());
  EXPECT_TRUE(back.values.lesion->after_convergence);
  EXPECT_EQ(back.values.lesion->units, (std::vector<int>{1, 4}));
}

TEST(Config, BadInputIsNamed) {
  EXPECT_NE(ErrorOf({{"plant", "pendulum"}}).find("unknown plant \"pendulum\""), std::string::npos);
  EXPECT_NE(ErrorOf({{"gama", 0.9}}).find("unknown config key \"gama\""), std::string::npos);
  EXPECT_NE(ErrorOf({{"n", "ten"}}).find("\"n\" must be an integer"), std::string::npos);
  EXPECT_NE(ErrorOf({{"n", 2.5}}).find("\"n\" must be an integer"), std::string::npos);
  EXPECT_NE(ErrorOf({{"gamma", 1.5}}).find("config key \"gamma\" must lie in (0, 1], got 1.5"), std::string::npos);
  EXPECT_NE(ErrorOf({{"gamma", 0}}).find("gamma"), std::string::npos);
  EXPECT_NE(ErrorOf({{"T", 299}}).find("below the number of unknowns p = 300"), std::string::npos);
  EXPECT_NE(ErrorOf({{"W0", {{1, 2}, {3, 4}}}}).find("W0 has shape 2×2"), std::string::npos);
  EXPECT_NE(ErrorOf({{"W0", "random"}}).find("W0"), std::string::npos);
  EXPECT_NE(ErrorOf({{"lesion", {{"units", {10}}}}}).find("lesion unit 10 is out of range"), std::string::npos);
  EXPECT_NE(ErrorOf({{"lesion", {{"units", {1, 1}}}}}).find("listed twice"), std::string::npos);
  EXPECT_NE(ErrorOf({{"lesion", {{"units", {1}}, {"at", "later"}}}}).find("lesion.at"), std::string::npos);
  EXPECT_NE(ErrorOf({{"sigma2", -1}}).find("sigma2"), std::string::npos);
  EXPECT_NE(ErrorOf({{"solver", "svd"}}).find("unknown solver"), std::string::npos);
  EXPECT_NE(ErrorOf({{"solver", "svd"}}).find("config key \"solver\": unknown solver \"svd\" (expected one of auto, qr, "
                                             "colpiv_qr, csne, cholqr2, normal, mixed)"),
            std::string::npos);
  EXPECT_EQ(Resolve(ConfigFromJson({{"solver", "cholqr2"}})).solver, LstsqSolver::kCholQR2);
  EXPECT_EQ(Resolve(Config{}).solver, LstsqSolver::kAuto);
  EXPECT_NE(ErrorOf({{"physics", {{"mass", 0}}}}).find("physics.mass"), std::string::npos);
  EXPECT_NE(ErrorOf({{"W0", "nominal"}}).find("W0 \"nominal\" is not defined for plant \"pointmass\""), std::string::npos);
  EXPECT_NE(ErrorOf(json::array()).find("JSON object"), std::string::npos);
  // A W0 of the right shape is accepted.
  EXPECT_EQ(ErrorOf({{"W0", MatrixToJson(Eigen::MatrixXd::Zero(10, 14))}}), "");
}

// null stands for "not used by this run" (config.json writes other plants' keys so): a type
// error for a key every run uses, refused by Resolve for a key the resolved run uses, accepted
// for one it does not use.
TEST(Config, NullIsRefusedForAKeyTheRunUses) {
  EXPECT_NE(ErrorOf({{"sigma2", nullptr}}).find("config key \"sigma2\" must not be null"), std::string::npos);
  EXPECT_NE(ErrorOf({{"plant", "cartpole"}, {"theta0_max", nullptr}})
                .find("config key \"theta0_max\" is null, but plant \"cartpole\" on the linear backend uses it"),
            std::string::npos);
  EXPECT_EQ(ErrorOf({{"theta0_max", nullptr}}), "");  // the point mass has no angle
  EXPECT_EQ(ErrorOf({{"cost", nullptr}}), "");  // an object key only the generic plant uses
  EXPECT_NE(ErrorOf({{"plant", "cartpole"}, {"physics", nullptr}}).find("\"physics.I\" is null"), std::string::npos);
}

TEST(Config, TheShippedModelIsNull) {
  EXPECT_EQ(ErrorOf({{"plant", "cartpole"}, {"backend", "mujoco"}, {"model", nullptr}}), "");
}

// A value that must be above zero says "positive" whether it is zero or negative, and the value
// is shown as written (1.5, not 1.500000).
TEST(Config, BoundsAreWordedAlikeAndShowTheValue) {
  EXPECT_NE(ErrorOf({{"physics", {{"mass", 0}}}}).find("\"physics.mass\" must be positive, got 0"), std::string::npos);
  EXPECT_NE(ErrorOf({{"physics", {{"mass", -1}}}}).find("\"physics.mass\" must be positive, got -1"), std::string::npos);
  EXPECT_NE(ErrorOf({{"physics", {{"bf", -1}}}}).find("\"physics.bf\" must be non-negative, got -1"), std::string::npos);
  EXPECT_NE(ErrorOf({{"tol", 0}}).find("\"tol\" must be positive, got 0"), std::string::npos);
  EXPECT_NE(ErrorOf({{"plant", "cartpole"}, {"theta0_max", 180}}).find("\"theta0_max\" must lie in [0, 180), got 180"),
            std::string::npos);
}

std::string SetError(const std::string& argument) {
  Config c;
  try {
    ApplySetArgument(c, argument);
    Resolve(c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// --set KEY=VALUE: VALUE as JSON, or else as text; a dotted key reaches inside an object key.
TEST(Config, SetArgumentReadsJsonOrText) {
  Config c;
  ApplySetArgument(c, "plant=cartpole");
  ApplySetArgument(c, "n=4");
  ApplySetArgument(c, "physics.mp=0.25");
  ApplySetArgument(c, "lesion={\"units\": [1], \"at\": \"converged\"}");
  ApplySetArgument(c, "W0=\"paper\"");
  const Settings s = Resolve(c);
  EXPECT_EQ(s.plant, "cartpole");
  EXPECT_EQ(s.n, 4);
  EXPECT_EQ(s.cartpole.mp, 0.25);
  ASSERT_TRUE(s.lesion.has_value());
  EXPECT_TRUE(s.lesion->after_convergence);
  EXPECT_EQ(s.W0, InitialPolicy::kPaper);
}

TEST(Config, SetArgumentErrorsBeginWithTheArgument) {
  EXPECT_EQ(SetError("n=0").rfind("--set n=0: config key \"n\" must lie in [1, 200]", 0), 0u) << SetError("n=0");
  EXPECT_NE(SetError("n").find("must be KEY=VALUE"), std::string::npos);
  EXPECT_NE(SetError("=3").find("must be KEY=VALUE"), std::string::npos);
  EXPECT_NE(SetError("gama=0.9").find("did you mean \"gamma\"?"), std::string::npos);
  EXPECT_NE(SetError("sigma2=null").find("must not be null"), std::string::npos);
  EXPECT_NE(SetError("n=" + std::string(100, '[') + std::string(100, ']')).find("nested deeper than 64"), std::string::npos);
}

TEST(Config, FileErrorsNameTheFile) {
  const std::string path = ::testing::TempDir() + "/epinet_config_gamma.json";
  { std::ofstream(path) << R"({"gamma": 1.5})"; }
  try {
    ConfigFromFile(path);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": config key \"gamma\" must lie in (0, 1], got 1.5");
  }
  std::remove(path.c_str());
}

TEST(Config, NonFiniteNumbersAreRejected) {
  json j;
  j["dt"] = std::numeric_limits<double>::infinity();
  EXPECT_NE(ErrorOf(j).find("\"dt\" must be finite"), std::string::npos);
  json w;
  w["W0"] = MatrixToJson(Eigen::MatrixXd::Zero(10, 14));
  w["W0"][0][0] = std::numeric_limits<double>::quiet_NaN();  // dumps as null
  EXPECT_NE(ErrorOf(json::parse(w.dump())).find("not a finite number"), std::string::npos);
}

}  // namespace
}  // namespace epinet
