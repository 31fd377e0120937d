// A control problem built from resolved settings (plants/problem.h).
#include <gtest/gtest.h>

#include "epinet/plants/problem.h"
#include "support/compare.h"
#include "support/paper_problem.h"

namespace epinet {
namespace {

using testing::CompareMatrices;
using testing::OptimalW;
using testing::PaperProblem;
using testing::Resolved;

TEST(Problem, ReadoutFromSeedAndInitialState) {
  Config s;
  Rng r1(42), r2(42), r3(43);
  s.Set("seed", 42);
  const Problem a = BuildProblem(Resolved(s), r1), b = BuildProblem(Resolved(s), r2);
  EXPECT_TRUE(CompareMatrices(a.b, b.b, 0));
  s.Set("seed", 43);
  const Problem c = BuildProblem(Resolved(s), r3);
  EXPECT_GT((a.b - c.b).norm(), 0.1);
  EXPECT_GE(a.b.minCoeff(), 0.0);
  EXPECT_LT(a.b.maxCoeff(), 1.0);
  EXPECT_EQ(a.D.mean(0), -1.0);  // Ψ0 = −p_T
  EXPECT_EQ(a.D.half_width.norm(), 0.0);
}

// The task's start is the plant's (the point mass at −p_T, the cart-pole at its 5°), and an
// amplitude given moves the cart-pole's.
TEST(Problem, TaskInitialStateIsThePlantsTaskStart) {
  const Problem pm = PaperProblem("pointmass");
  const Eigen::VectorXd pm0 = TaskInitialState(pm);
  EXPECT_EQ(pm0.head(2), -pm.settings.target);
  EXPECT_EQ(pm0.tail(pm0.size() - 2).norm(), 0.0);
  const Problem cp = PaperProblem("cartpole");
  EXPECT_NEAR(TaskInitialState(cp)(1), 5.0 * M_PI / 180.0, 1e-15);
  EXPECT_NEAR(TaskInitialState(cp, 2.0)(1), 2.0 * M_PI / 180.0, 1e-15);
}

// The task episode records every state it reached and the cost Σ Ω'QΩ + u'Ru of the closed loop.
TEST(Problem, TaskEpisodeRecordsTheTrajectoryAndItsCost) {
  const Problem pm = PaperProblem("pointmass");
  auto plant = MakeLinearPlant(pm);
  const Eigen::MatrixXd W = OptimalW(pm);
  const Eigen::VectorXd x0 = TaskInitialState(pm);
  const TaskOutcome t = RunTaskEpisode(pm, *plant, W, x0, 7);
  ASSERT_EQ(t.trajectory.size(), 8u);
  const AugmentedSystem sys = pm.PaperSystem();
  Eigen::VectorXd x = x0;
  double cost = 0;
  for (int k = 0; k < 7; ++k) {
    const Eigen::VectorXd u = W * x;
    cost += x.dot(pm.cost.Q * x) + u.dot(pm.cost.R * u);
    x = sys.A * x + sys.B * u;
  }
  EXPECT_TRUE(CompareMatrices(t.trajectory.back(), x, 1e-12, true));
  EXPECT_NEAR(t.cost / cost, 1.0, 1e-12);
  EXPECT_FALSE(t.diverged);
}


}  // namespace
}  // namespace epinet
