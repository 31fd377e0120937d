// Algorithm 1 (docs/method.md §2): features, the Bellman identity on recorded data, equality with
// Hewer's policy iteration, convergence, thresholds and failure statuses, lesions.
#include <gtest/gtest.h>

#include <cmath>

#include "epinet/learning/greedy_policy.h"
#include "epinet/plants/resolve.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/models/linear_plant.h"
#include "epinet/known_model/lqr.h"
#include "epinet/learning/policy_iteration.h"
#include "epinet/plants/problem.h"
#include "epinet/learning/quadratic_features.h"
#include "support/compare.h"

#include "support/settings.h"

namespace epinet {
using testing::Resolved;
namespace {

using testing::CompareMatrices;
using testing::RelFro;

struct Fixture {
  Problem pr;
  std::unique_ptr<Plant> plant;
  PolicyIterationSettings ps;
};

Fixture Make(std::string plant, std::uint64_t seed, int n = 10) {
  Config s;
  s.Set("plant", plant);
  s.Set("seed", seed);
  s.Set("n", n);
  s.Set("T", (plant == "pointmass") ? 500 : 400);
  if (FeatureCount(4 + 2 * n) > s.values.T) s.Set("T", 2 * FeatureCount(4 + 2 * n));
  Rng rng(seed);
  Fixture f{BuildProblem(Resolved(s), rng), nullptr, {}};
  f.plant = MakeLinearPlant(f.pr);
  f.ps.T = s.values.T;
  return f;
}

// Φ_t' θ_W = c_t on every sample of a recorded episode, for the known H_W (docs/method.md §2).
TEST(Learner, BellmanIdentityOnRecordedEpisode) {
  for (std::string plant : {"pointmass", "cartpole"}) {
    Fixture f = Make(plant, 3);
    const AugmentedSystem sys = f.pr.PaperSystem();
    const MatrixXd& W = f.pr.W0;
    const MatrixXd P = PolicyValue(sys.A, sys.B, f.pr.cost.Q, f.pr.cost.R, W, f.ps.gamma);
    const VectorXd theta = PackSymmetric(QFunction(sys.A, sys.B, f.pr.cost.Q, f.pr.cost.R, P, f.ps.gamma));
    Rng rng(9);
    EpisodeData data;
    CollectEpisode(*f.plant, f.pr.cost, f.pr.D, W, f.ps, rng, data);
    ASSERT_EQ(data.steps, f.ps.T);
    const VectorXd residual = data.Phi * theta - data.y;
    // Relative to the size of the terms that cancel in each sample.
    const VectorXd scale = (data.Phi.cwiseAbs() * theta.cwiseAbs()).cwiseMax(data.y.cwiseAbs());
    EXPECT_LT((residual.cwiseAbs().array() / scale.array()).maxCoeff(), 1e-12) << plant;
  }
}

// With T ≥ p well-excited samples, one regression + greedy step equals one Hewer step.
TEST(Learner, OneLeastSquaresStepEqualsOneHewerStep) {
  for (std::string plant : {"pointmass", "cartpole"}) {
    Fixture f = Make(plant, 5);
    const AugmentedSystem sys = f.pr.PaperSystem();
    const MatrixXd& W = f.pr.W0;
    const MatrixXd P = PolicyValue(sys.A, sys.B, f.pr.cost.Q, f.pr.cost.R, W, f.ps.gamma);
    const MatrixXd HW = QFunction(sys.A, sys.B, f.pr.cost.Q, f.pr.cost.R, P, f.ps.gamma);
    const MatrixXd W_hewer = GreedyPolicy(HW, f.pr.n);
    f.ps.max_iter = 1;
    Rng rng(11);
    const LearnResult r = RunPolicyIteration(*f.plant, f.pr.cost, f.pr.D, W, f.ps, rng);
    ASSERT_EQ(r.history.size(), 1u);
    const double h_err = RelFro(r.history[0].H, HW);
    EXPECT_LT(h_err, 1e-10) << plant;
    // Perturbation bound of W = −H22⁻¹H21: relative error ≲ cond(H22) · relative error of H.
    Eigen::JacobiSVD<MatrixXd> svd(HW.bottomRightCorner(f.pr.n, f.pr.n));
    const double cond = svd.singularValues()(0) / svd.singularValues().tail(1)(0);
    EXPECT_LT(RelFro(r.W, W_hewer), 10 * cond * h_err + 1e-14) << plant << " cond(H22) = " << cond;
  }
}

TEST(Learner, ConvergesOnBothPlantsForSeveralSeeds) {
  for (std::string plant : {"pointmass", "cartpole"})
    for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
      Config s;
      s.Set("plant", plant);
      s.Set("seed", seed);
      const LearnReport rep = RunLearn(Resolved(s));
      EXPECT_EQ(rep.learn.status, LearnStatus::kConverged) << plant << " seed " << seed;
      EXPECT_LE(rep.W_rel_err, 1e-8) << plant << " seed " << seed;
      EXPECT_NEAR(rep.J_ratio, 1.0, 1e-9);
      EXPECT_TRUE(rep.task.success) << plant << " seed " << seed;
      // docs/method.md §2: ~9–10 episodes for the point mass from W0 = 0, ~6 for the cart-pole.
      EXPECT_LE(rep.learn.iterations, plant == "pointmass" ? 12 : 9);
      // Every learned H equals the known H_{W_k} to round-off.
      for (const IterationMetrics& m : rep.metrics) EXPECT_LT(m.H_eval_err, 1e-9);
    }
}

TEST(Learner, SameSeedSameBits) {
  Config s;
  s.Set("plant", "cartpole");
  s.Set("seed", 17);
  const LearnReport a = RunLearn(Resolved(s)), b = RunLearn(Resolved(s));
  EXPECT_TRUE(CompareMatrices(a.learn.W, b.learn.W, 0));
  EXPECT_EQ(a.learn.iterations, b.learn.iterations);
}

TEST(Learner, SolversAgreeNormalEquationsLoseDigits) {
  Config s;
  s.Set("seed", 2);
  s.Set("solver", ToString(LstsqSolver::kColPivQR));
  const LearnReport cp = RunLearn(Resolved(s));
  EXPECT_EQ(cp.learn.status, LearnStatus::kConverged);
  EXPECT_LE(cp.W_rel_err, 1e-8);
  s.Set("solver", ToString(LstsqSolver::kNormal));
  const LearnReport ne = RunLearn(Resolved(s));
  s.Set("solver", ToString(LstsqSolver::kQR));
  const LearnReport qr = RunLearn(Resolved(s));
  EXPECT_LT(qr.W_rel_err, ne.W_rel_err);  // squaring cond(Φ) costs digits
}

TEST(Learner, BelowThresholdTIsRankDeficient) {
  Fixture f = Make("pointmass", 1);
  f.ps.T = 299;  // p = 300
  Rng rng(1);
  const LearnResult r = RunPolicyIteration(*f.plant, f.pr.cost, f.pr.D, f.pr.W0, f.ps, rng);
  EXPECT_EQ(r.status, LearnStatus::kRankDeficient);
  EXPECT_EQ(r.iterations, 1);
  f.ps.T = 300;  // the sharp threshold: exactly determined and still exact
  const LearnResult ok = RunPolicyIteration(*f.plant, f.pr.cost, f.pr.D, f.pr.W0, f.ps, rng);
  EXPECT_NE(ok.status, LearnStatus::kRankDeficient);
}

TEST(Learner, ZeroPolicyOnCartPoleDiverges) {
  Fixture f = Make("cartpole", 1);
  Rng rng(1);
  const LearnResult r =
      RunPolicyIteration(*f.plant, f.pr.cost, f.pr.D, MatrixXd::Zero(10, 14), f.ps, rng);
  EXPECT_EQ(r.status, LearnStatus::kDiverged);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_NE(r.message.find("exceeded"), std::string::npos);
}

TEST(Learner, LesionScheduleAtEpisodeAndAfterConvergence) {
  // Point mass, 80 % lesioned at k1 = 5: the learner converges to the lesioned optimum.
  Config s;
  s.Set("seed", 4);
  s.Set("lesion", LesionJson(LesionSchedule{{0, 1, 2, 3, 4, 5, 6, 7}, 5, false}));
  LearnReport rep = RunLearn(Resolved(s));
  EXPECT_EQ(rep.learn.lesion_episode, 5);
  for (const IterationRecord& r : rep.learn.history) EXPECT_EQ(r.lesioned, r.k >= 5);
  EXPECT_EQ(rep.learn.status, LearnStatus::kConverged);
  EXPECT_LE(rep.W_rel_err, 1e-8);
  EXPECT_GT(RelFro(rep.W_star, rep.W_star_intact), 1e-3);
  EXPECT_TRUE(rep.task.success);

  s.Set("lesion", LesionJson(LesionSchedule{{2, 5}, 0, true}));
  rep = RunLearn(Resolved(s));
  ASSERT_GT(rep.learn.lesion_episode, 0);
  EXPECT_FALSE(rep.learn.history[rep.learn.lesion_episode - 1].lesioned);
  EXPECT_TRUE(rep.learn.history[rep.learn.lesion_episode].lesioned);
  EXPECT_EQ(rep.learn.status, LearnStatus::kConverged);
  EXPECT_LE(rep.W_rel_err, 1e-8);
}

}  // namespace
}  // namespace epinet
