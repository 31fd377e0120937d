// The experiments beyond the paper (studies/beyond_paper.h): a recovery table cell and its curves.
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

TEST(BeyondPaper, RecoveryTableCellAndCurves) {
  RecoveryTableSpec spec;
  spec.base.Set("plant", "cartpole");
  spec.fractions = {0.5};
  spec.timings = {LesionTiming::kAfterConvergence};
  spec.seeds = {2};
  spec.subsets = 1;
  const std::vector<RecoveryCell> cells = RecoveryTable(spec);
  ASSERT_EQ(cells.size(), 1u);
  EXPECT_EQ(cells[0].trials, 1);
  EXPECT_EQ(cells[0].feasible, 1);
  EXPECT_EQ(cells[0].without, 0);
  EXPECT_EQ(cells[0].with_feasible, 1);
  EXPECT_GT(cells[0].samples_with, cells[0].samples_without);
  // The paper's lesion times (docs/method.md §5): episode 0, episode k1 = 5, after convergence.
  const LesionSchedule before = LesionAt(LesionTiming::kBefore, {2}), at_k1 = LesionAt(LesionTiming::kAtK1, {2}),
                       after = LesionAt(LesionTiming::kAfterConvergence, {2});
  EXPECT_EQ(before.at_episode, 0);
  EXPECT_FALSE(before.after_convergence);
  EXPECT_EQ(at_k1.at_episode, 5);
  EXPECT_FALSE(at_k1.after_convergence);
  EXPECT_TRUE(after.after_convergence);
  EXPECT_EQ(at_k1.units, std::vector<int>{2});
  EXPECT_EQ(LesionAt(LesionTiming::kAtK1, {2}, 3).at_episode, 3);
  EXPECT_EQ(LesionSubset(10, 0.5, 2, 0), LesionSubset(10, 0.5, 2, 0));
  EXPECT_EQ(LesionSubset(10, 0.8, 2, 0).size(), 8u);

  Config base;
  base.Set("plant", "cartpole");
  const auto curves = SamplesToAccuracy(base, {Strategy::kPaper, Strategy::kReuse}, {1});
  ASSERT_EQ(curves.size(), 2u);
  EXPECT_GE(static_cast<double>(curves[0].samples_to_tol) / curves[1].samples_to_tol, 5.0);
  EXPECT_TRUE(std::is_sorted(curves[0].samples.begin(), curves[0].samples.end()));

  const auto zero = AnnealFromZero(base, {3});
  ASSERT_EQ(zero.size(), 1u);
  EXPECT_EQ(zero[0].status, LearnStatus::kConverged);
  EXPECT_TRUE(zero[0].task_success);
  EXPECT_LE(zero[0].W_rel_err, 1e-8);
  EXPECT_EQ(zero[0].stage_gammas.back(), 0.99);
  EXPECT_TRUE(std::is_sorted(zero[0].stage_gammas.begin(), zero[0].stage_gammas.end()));
}

}  // namespace
}  // namespace epinet
