// The strategy registry (learning/strategy.h): its config keys round-trip and bad values are named.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "epinet/studies/beyond_paper.h"
#include "epinet/plants/resolve.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"
#include "epinet/learning/discount_annealing.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/known_model/lqr.h"
#include "epinet/plants/problem.h"
#include "epinet/learning/sample_reuse.h"
#include "epinet/learning/strategy.h"
#include "support/compare.h"
#include "epinet/learning/transitions.h"

#include "support/settings.h"

namespace epinet {
using testing::Resolved;
namespace {

using testing::RelFro;

TEST(Strategies, ConfigKeysRoundTripAndBadValues) {
  const json j = json::parse(R"({"plant": "cartpole", "strategy": "anneal", "W0": "zero",
                                 "rollout_length": 12, "gamma0": 0.3, "recover": false})");
  Config s = ConfigFromJson(j);
  EXPECT_EQ(s.values.strategy.kind, Strategy::kAnneal);
  EXPECT_EQ(s.values.strategy.anneal.rollout_length, 12);
  EXPECT_FALSE(s.values.strategy.recover_enabled());
  Config back = ConfigFromJson(json::parse(SettingsToJson(Resolved(s)).dump()));
  EXPECT_EQ(SettingsToJson(Resolved(back)), SettingsToJson(Resolved(s)));
  Config d;
  // config.json holds every key: the paper's strategy is named, its recovery off by default.
  EXPECT_EQ(SettingsToJson(Resolved(d))["strategy"], "paper");
  EXPECT_TRUE(SettingsToJson(Resolved(d))["recover"].is_null());
  EXPECT_EQ(SettingsToJson(Resolved(d)).size(), ConfigKeys().size());
  EXPECT_TRUE(Settings{}.strategy.recover_enabled() == false);
  auto error = [](const char* text) {
    try {
      Resolve(ConfigFromJson(json::parse(text)));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error(R"({"strategy": "gradient"})").find("unknown strategy"), std::string::npos);
  EXPECT_NE(error(R"({"recover": 1})").find("recover"), std::string::npos);
  EXPECT_NE(error(R"({"rollout_length": 1})").find("rollout_length"), std::string::npos);
  EXPECT_NE(error(R"({"gamma0": 1.5})").find("gamma0"), std::string::npos);
  EXPECT_NE(error(R"({"strategy": "reuse", "recover": true})").find("recover"), std::string::npos);
  EXPECT_NE(error(R"({"strategy": "reuse", "episode_length": 100})").find("unknowns"), std::string::npos);
}

}  // namespace
}  // namespace epinet
