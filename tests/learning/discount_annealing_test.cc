// Discount annealing and lesion recovery (learning/discount_annealing.h, docs/beyond_the_paper.md):
// annealing from W0 = 0 to the optimum, recovery from a lesion with its fall-back. The known-model
// numerics (lqr.h) serve only as the oracle here.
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

Config CartPole(std::uint64_t seed, Strategy kind) {
  Config s;
  s.Set("plant", "cartpole");
  s.Set("seed", seed);
  s.Set("strategy", ToString(kind));
  return s;
}

// The growth rate of noise-free rollouts is the closed loop's spectral radius: open-loop
// cart-pole ρ(A) = 1.5565 (docs/method.md §4).
TEST(Annealing, GrowthRateMeasuresTheSpectralRadius) {
  Config s = CartPole(1, Strategy::kAnneal);
  Rng rng(s.values.seed);
  const Problem pr = BuildProblem(Resolved(s), rng);
  auto plant = MakeLinearPlant(pr);
  const AugmentedSystem sys = pr.PaperSystem();
  const Eigen::MatrixXd W0 = Eigen::MatrixXd::Zero(s.values.n, Resolved(s).state_dim());
  PolicyIterationSettings ps;
  const GrowthEstimate g = MeasureGrowthRate(*plant, pr.D, W0, 60, 4, ps, rng);
  EXPECT_NEAR(g.rate, SpectralRadius(sys.A), 1e-3 * SpectralRadius(sys.A));
  EXPECT_NEAR(SpectralRadius(sys.A), 1.5565, 1e-4);
  // The stabilising nominal W0 decays: γ = target at once.
  const GrowthEstimate gn = MeasureGrowthRate(*plant, pr.D, pr.W0, 60, 4, ps, rng);
  EXPECT_NEAR(gn.rate, SpectralRadius(sys.A + sys.B * pr.W0), 0.02);
  EXPECT_EQ(DiscountFromGrowth(0.98, 0.95, 0.99), 0.99);
  EXPECT_NEAR(DiscountFromGrowth(1.5, 0.9, 0.99), 0.36, 1e-15);
  EXPECT_EQ(RolloutLengthFromGrowth(1.5565, 10.0, 20), 5);
  EXPECT_EQ(RolloutLengthFromGrowth(1.05, 10.0, 20), 20);
}
// P = [I; W]'H[I; W] ≻ 0 certifies admissibility; its bound γ/(1−λ) is a true bound.
TEST(Annealing, CertificateFromTheQFunction) {
  Config s = CartPole(2, Strategy::kAnneal);
  Rng rng(s.values.seed);
  const Problem pr = BuildProblem(Resolved(s), rng);
  const AugmentedSystem sys = pr.PaperSystem();
  const double gamma = 0.3;
  const Eigen::MatrixXd W0 = Eigen::MatrixXd::Zero(s.values.n, Resolved(s).state_dim());
  ASSERT_TRUE(IsAdmissible(sys.A, sys.B, W0, gamma));  // 0.3 · 1.5565² < 1
  const Eigen::MatrixXd P = PolicyValue(sys.A, sys.B, pr.cost.Q, pr.cost.R, W0, gamma);
  const Eigen::MatrixXd H = QFunction(sys.A, sys.B, pr.cost.Q, pr.cost.R, P, gamma);
  const AdmissibilityCertificate c = CertifyFromQFunction(H, W0, pr.cost, gamma);
  ASSERT_TRUE(c.admissible) << c.reason;
  EXPECT_GT(c.gamma_bound, gamma);
  EXPECT_TRUE(IsAdmissible(sys.A, sys.B, W0, 0.999 * c.gamma_bound));
  EXPECT_LE(c.gamma_bound, 1.0 / std::pow(SpectralRadius(sys.A), 2) * (1 + 1e-12));

  // The bound is tight for a policy that acts: with Qbar = Q + W'RW and P = Qbar + γ Acl'P Acl,
  // γ_b = γ / (1 − λ_min(Qbar, P)) is the largest discount with P − γ_b Acl'P Acl ⪰ 0, so that
  // matrix has a zero eigenvalue relative to P.
  const Eigen::MatrixXd W = DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, 0.99).W;
  const double g2 = 0.5;
  const Eigen::MatrixXd P2 = PolicyValue(sys.A, sys.B, pr.cost.Q, pr.cost.R, W, g2);
  const AdmissibilityCertificate c2 =
      CertifyFromQFunction(QFunction(sys.A, sys.B, pr.cost.Q, pr.cost.R, P2, g2), W, pr.cost, g2);
  ASSERT_TRUE(c2.admissible) << c2.reason;
  ASSERT_TRUE(std::isfinite(c2.gamma_bound));
  const Eigen::MatrixXd Acl = sys.A + sys.B * W;
  const Eigen::MatrixXd Mb = P2 - c2.gamma_bound * Acl.transpose() * P2 * Acl;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> tight(0.5 * (Mb + Mb.transpose()), P2,
                                                                  Eigen::EigenvaluesOnly);
  EXPECT_NEAR(tight.eigenvalues().minCoeff(), 0.0, 1e-8);

  // From data at γ = 0.99, where W0 = 0 is not admissible: the regression returns the
  // indefinite Stein solution and the certificate refuses it.
  auto plant = MakeLinearPlant(pr);
  TransitionBuffer buf(Resolved(s).state_dim(), s.values.n);
  RolloutRequest req;
  req.length = 5;
  req.total_steps = 400;
  req.sigma2 = Resolved(s).sigma2;
  CollectRollouts(*plant, pr.cost, pr.D, W0, req, rng, buf);
  const Evaluation ev = EvaluatePolicy(buf, W0, 0.99, LstsqSolver::kQR);
  ASSERT_TRUE(ev.ls.full_rank);
  EXPECT_FALSE(CertifyFromQFunction(ev.H, W0, pr.cost, 0.99).admissible);
  const Evaluation ok = EvaluatePolicy(buf, W0, gamma, LstsqSolver::kQR);
  ASSERT_TRUE(ok.ls.full_rank);
  EXPECT_LT(RelFro(ok.H, H), 1e-9);  // short rollouts identify H_W exactly
}
// Discount annealing: the cart-pole from W0 = 0 converges to W* and does the task.
TEST(Annealing, CartPoleFromZeroReachesTheOptimum) {
  for (std::uint64_t seed : {1, 2}) {
    Config s = CartPole(seed, Strategy::kAnneal);
    s.Set("W0", ToString(InitialPolicy::kZero));
    const LearnReport rep = RunLearn(Resolved(s));
    ASSERT_EQ(rep.learn.status, LearnStatus::kConverged) << rep.learn.message;
    EXPECT_LE(rep.W_rel_err, 1e-8) << "seed " << seed;
    EXPECT_TRUE(rep.task.success);
    const auto& h = rep.learn.history;
    EXPECT_LT(h.front().gamma, 0.5);  // 0.95² / 1.5565² = 0.37
    EXPECT_EQ(h.back().gamma, s.values.gamma);
    int stages = 1;
    for (size_t i = 1; i < h.size(); ++i) {
      EXPECT_GE(h[i].gamma, h[i - 1].gamma) << "no fall-back expected on the intact plant";
      stages += h[i].gamma != h[i - 1].gamma;
      EXPECT_GT(h[i].samples, 0);
    }
    EXPECT_GE(stages, 3);
    EXPECT_LE(stages, 12);
    EXPECT_LT(TotalSamples(rep.learn), 40000);
    // Every learned H_k is the known Q-function of W_k at its own γ_k.
    for (const IterationMetrics& m : rep.metrics) EXPECT_LT(m.H_eval_err, 1e-8);
  }
  // Algorithm 1 from the same W0 = 0 explodes in its first episode (docs/method.md §4).
  Config s = CartPole(1, Strategy::kPaper);
  s.Set("W0", ToString(InitialPolicy::kZero));
  EXPECT_EQ(RunLearn(Resolved(s)).learn.status, LearnStatus::kDiverged);
}
TEST(Annealing, WithoutLesionPaperPlusRecoveryIsAlgorithmOne) {
  Config s = CartPole(3, Strategy::kPaper);
  const LearnReport a = RunLearn(Resolved(s));
  s.Set("recover", true);
  const LearnReport b = RunLearn(Resolved(s));
  ASSERT_EQ(a.learn.history.size(), b.learn.history.size());
  EXPECT_TRUE(testing::CompareMatrices(a.learn.W, b.learn.W, 0));
  EXPECT_EQ(b.learn.status, LearnStatus::kConverged);
}
// Lesion recovery: a 50 % lesion after convergence destabilises the cart-pole's policy in use (the
// LQR gain margin downward is ~10 %, docs/method.md §5). Algorithm 1 explodes; with recovery the
// learner detects it from data, anneals from the current W and converges to the lesioned optimum.
TEST(Recovery, HalfLesionAfterConvergenceOnTheCartPole) {
  Config s = CartPole(1, Strategy::kPaper);
  s.Set("lesion", LesionJson(LesionSchedule{{1, 3, 5, 7, 9}, 0, true}));
  const LearnReport plain = RunLearn(Resolved(s));
  ASSERT_GT(plain.learn.lesion_episode, 0);
  EXPECT_EQ(plain.learn.status, LearnStatus::kDiverged);
  EXPECT_FALSE(plain.task.success);

  for (Strategy kind : {Strategy::kPaper, Strategy::kAnneal}) {
    Config r = s;
    r.Set("strategy", ToString(kind));
    r.Set("recover", true);
    const LearnReport rep = RunLearn(Resolved(r));
    SCOPED_TRACE(ToString(kind));
    ASSERT_EQ(rep.learn.status, LearnStatus::kConverged) << rep.learn.message;
    ASSERT_GT(rep.learn.lesion_episode, 0);
    EXPECT_EQ(rep.final_lesion, s.values.lesion->units);
    EXPECT_LE(rep.W_rel_err, 1e-8);  // against the lesioned plant's optimum
    EXPECT_GT(RelFro(rep.W_star, rep.W_star_intact), 0.1);
    EXPECT_TRUE(rep.task.success);
    // The fall-back shows in the records: γ drops below the target after the lesion and
    // climbs back to it.
    double lowest = 1.0;
    for (const IterationRecord& h : rep.learn.history)
      if (h.k >= rep.learn.lesion_episode) lowest = std::min(lowest, h.gamma);
    EXPECT_LT(lowest, 0.9);
    EXPECT_EQ(rep.learn.history.back().gamma, s.values.gamma);
  }
  // Without recovery the annealing strategy stops as Algorithm 1 does, with a reason.
  Config off = s;
  off.Set("strategy", ToString(Strategy::kAnneal));
  off.Set("recover", false);
  const LearnReport rep = RunLearn(Resolved(off));
  EXPECT_EQ(rep.learn.status, LearnStatus::kDiverged);
  EXPECT_FALSE(rep.learn.message.empty());
}
// The annealing schedule's bookkeeping in the records of a recovery: a fall-back (the policy in
// use found inadmissible: no improved policy) lowers γ to at most 0.8 × the failed γ, and every
// new discount stage starts its stop rule afresh (no ΔH against another stage's H).
// The second case (seed 2, unit 0 lesioned) is a barely inadmissible policy, whose measured
// growth alone would suggest a γ above 0.8 × the failed one.
TEST(Recovery, FallBackLowersGammaAndStagesStartAfresh) {
  for (auto [seed, units] : {std::pair<int, std::vector<int>>{1, {1, 3, 5, 7, 9}}, {2, {0}}}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Config s = CartPole(seed, Strategy::kPaper);
    s.Set("lesion", LesionJson(LesionSchedule{units, 0, true}));
    s.Set("recover", true);
    const LearnReport rep = RunLearn(Resolved(s));
    ASSERT_EQ(rep.learn.status, LearnStatus::kConverged) << rep.learn.message;
    const auto& h = rep.learn.history;
    int fall_backs = 0, stage_starts = 0;
    for (size_t i = 0; i + 1 < h.size(); ++i) {
      if (h[i].W_next.size() == 0) {
        ++fall_backs;
        EXPECT_LE(h[i + 1].gamma, 0.8 * h[i].gamma) << "record " << i;
      }
      if (h[i + 1].gamma != h[i].gamma) {
        ++stage_starts;
        EXPECT_TRUE(std::isnan(h[i + 1].dH_rel)) << "record " << i + 1 << " at gamma " << h[i + 1].gamma;
      }
    }
    EXPECT_GE(fall_backs, 1);
    EXPECT_GE(stage_starts, 2);
  }
}
// A lesion that keeps the policy admissible needs no annealing: recovery changes nothing.
TEST(Recovery, PointMassLesionNeedsNoFallBack) {
  Config s;
  s.Set("seed", 4);
  s.Set("lesion", LesionJson(LesionSchedule{{0, 1, 2, 3, 4, 5, 6, 7}, 5, false}));
  const LearnReport a = RunLearn(Resolved(s));
  s.Set("recover", true);
  const LearnReport b = RunLearn(Resolved(s));
  EXPECT_EQ(b.learn.status, LearnStatus::kConverged);
  EXPECT_TRUE(testing::CompareMatrices(a.learn.W, b.learn.W, 0));
  for (const IterationRecord& h : b.learn.history) EXPECT_EQ(h.gamma, s.values.gamma);
}

}  // namespace
}  // namespace epinet
