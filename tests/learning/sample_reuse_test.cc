// Sample reuse (learning/sample_reuse.h, docs/beyond_the_paper.md): fewer samples to the optimum
// than Algorithm 1. The known-model numerics (lqr.h) serve only as the oracle here.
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

// Sample reuse reaches ‖W − W*‖/‖W*‖ ≤ 1e-8 with ≥ 5× fewer environment steps.
TEST(Reuse, FewerSamplesToTheOptimumThanAlgorithmOne) {
  for (std::string plant : {"pointmass", "cartpole"})
    for (std::uint64_t seed : {1, 2}) {
      Config s;
      s.Set("plant", plant);
      s.Set("seed", seed);
      const LearnReport paper = RunLearn(Resolved(s));
      s.Set("strategy", ToString(Strategy::kReuse));
      const LearnReport reuse = RunLearn(Resolved(s));
      SCOPED_TRACE(plant + " seed " + std::to_string(seed));
      ASSERT_EQ(reuse.learn.status, LearnStatus::kConverged) << reuse.learn.message;
      EXPECT_LE(reuse.W_rel_err, 1e-8);
      EXPECT_TRUE(reuse.task.success);
      const long long n_paper = SamplesTo(paper, 1e-8), n_reuse = SamplesTo(reuse, 1e-8);
      ASSERT_GT(n_paper, 0);
      ASSERT_GT(n_reuse, 0);
      EXPECT_GE(static_cast<double>(n_paper) / n_reuse, 5.0) << n_paper << " vs " << n_reuse;
      EXPECT_EQ(TotalSamples(reuse.learn), reuse.learn.history.front().samples) << "one batch sufficed";
      // Each H_k, learned off-policy from W0's episode, is the known Q-function of W_k.
      for (const IterationMetrics& m : reuse.metrics) EXPECT_LT(m.H_eval_err, 1e-6);
    }
}
// Rank deficiency (T < p in the batch) asks for more excitation instead of failing.
TEST(Reuse, ShortBatchCollectsMoreEpisodes) {
  Config s;
  s.Set("plant", "cartpole");
  s.Set("seed", 3);
  PolicyIterationSettings ps;
  ps.T = Resolved(s).T;
  Rng rng(s.values.seed);
  const Problem pr = BuildProblem(Resolved(s), rng);
  auto plant = MakeLinearPlant(pr);
  ReuseSettings rs;
  rs.episode_length = 200;  // p = 300: two episodes are needed
  const LearnResult r = RunSampleReuse(*plant, pr.cost, pr.D, pr.W0, ps, rs, rng);
  ASSERT_EQ(r.status, LearnStatus::kConverged) << r.message;
  ASSERT_GE(r.history.size(), 2u);
  EXPECT_TRUE(r.history[0].H.size() == 0);  // rank deficient: no H, one more episode
  EXPECT_EQ(r.history[1].samples, 200);
  const AugmentedSystem sys = pr.PaperSystem();
  const DareResult opt = DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, s.values.gamma);
  EXPECT_LE(RelFro(r.W, opt.W), 1e-8);
}

}  // namespace
}  // namespace epinet
