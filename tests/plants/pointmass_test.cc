// The paper's point mass as a registered plant (plants/pointmass.h): its defaults and task check.
#include <gtest/gtest.h>

#include "epinet/models/linear_plant.h"
#include "epinet/plants/pointmass.h"
#include "epinet/plants/registry.h"
#include "support/compare.h"
#include "support/paper_problem.h"

namespace epinet {
namespace {

using testing::CompareMatrices;
using testing::OptimalW;
using testing::PaperProblem;
using testing::Resolved;

// The task check (docs/method.md §3): W* ends at the target, W = 0 stays at −p_T.
TEST(PointMassTask, EndsWithinTheToleranceOfTheTarget) {
  const Problem pm = PaperProblem("pointmass");
  auto pm_plant = MakeLinearPlant(pm);
  const MatrixXd W_pm = OptimalW(pm);
  const TaskOutcome reached = RunTaskCheck(pm, *pm_plant, W_pm);
  EXPECT_LE(reached.final_error, PointMassTaskBound(pm.settings));
  EXPECT_TRUE(reached.success);
  const TaskOutcome idle = RunTaskCheck(pm, *pm_plant, MatrixXd::Zero(W_pm.rows(), W_pm.cols()));
  EXPECT_NEAR(idle.final_error, pm.settings.target.norm(), 1e-12);
  EXPECT_FALSE(idle.success);
}

TEST(PointMassTask, ResultFieldsAreTheDistanceAndTheTolerance) {
  const Problem pm = PaperProblem("pointmass");
  TaskOutcome t;
  t.final_error = 0.01;
  const nlohmann::json j = pm.plant().TaskJson(pm, t);
  EXPECT_EQ(j.at("final_distance").get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(j.at("tolerance").get<double>(), 0.05 * pm.settings.target.norm());
}

TEST(PointMassDefaults, ThePapersValues) {
  const Settings s = Resolved(Config{});
  EXPECT_EQ(s.plant, "pointmass");
  EXPECT_EQ(s.T, 500);
  EXPECT_EQ(s.sigma2, 0.01);
  EXPECT_EQ(s.tol, 1e-6);
  EXPECT_EQ(s.W0, InitialPolicy::kZero);
}

TEST(PointMassDefaults, MassMustBePositive) {
  Config c;
  // Past the key's reader (which refuses 0 too, config_keys_test.cc): the plant's own check.
  c.values.pointmass.mass = 0.0;
  c.given.insert("physics.mass");
  try {
    Resolved(c);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("physics.mass must be positive"), std::string::npos) << e.what();
  }
}


}  // namespace
}  // namespace epinet
