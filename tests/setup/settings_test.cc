// Settings ↔ JSON: defaults are the paper's values, a round trip is exact, bad input is named.
#include <gtest/gtest.h>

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

TEST(Config, DefaultsAreThePapersValues) {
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
  EXPECT_NE(ErrorOf({{"gamma", 1.5}}).find("gamma must lie in (0, 1]"), std::string::npos);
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

// Every plant's settings pass the same checks once their defaults are filled in: the generic
// MJCF plant (its mapping counted from its model) is refused the same bad values as
// the presets — an oversized regression, a reuse batch below p, a repeated lesion unit.
TEST(Config, TheMjcfPlantPassesTheCommonChecks) {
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

TEST(Config, NonFiniteNumbersAreRejected) {
  json j;
  j["dt"] = std::numeric_limits<double>::infinity();
  EXPECT_NE(ErrorOf(j).find("\"dt\" must be finite"), std::string::npos);
  json w;
  w["W0"] = MatrixToJson(Eigen::MatrixXd::Zero(10, 14));
  w["W0"][0][0] = std::numeric_limits<double>::quiet_NaN();  // dumps as null
  EXPECT_NE(ErrorOf(json::parse(w.dump())).find("not a finite number"), std::string::npos);
}

TEST(Io, CsvNumbersRoundTrip) {
  for (double v : {0.1, 1.0 / 3.0, 1e-300, -2.5e17, 123456789.0}) EXPECT_EQ(std::stod(CsvNumber(v)), v);
  EXPECT_EQ(CsvNumber(0.1), "0.1");
  EXPECT_EQ(CsvNumber(std::numeric_limits<double>::quiet_NaN()), "nan");
}

}  // namespace
}  // namespace epinet
