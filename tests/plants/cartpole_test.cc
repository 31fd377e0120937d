// The paper's cart-pole as a registered plant (plants/cartpole.h): its defaults, its nominal W0
// and its task check.
#include <gtest/gtest.h>

#include "epinet/known_model/lqr.h"
#include "epinet/models/linear_plant.h"
#include "epinet/plants/cartpole.h"
#include "epinet/plants/registry.h"
#include "support/compare.h"
#include "support/paper_problem.h"

namespace epinet {
namespace {

using testing::CompareMatrices;
using testing::OptimalW;
using testing::PaperProblem;
using testing::Resolved;

TEST(NominalW0, StabilisesTheTrueCartPole) {
  const Problem pr = PaperProblem("cartpole");
  const AugmentedSystem sys = pr.PaperSystem();
  EXPECT_FALSE(IsAdmissible(sys.A, sys.B, MatrixXd::Zero(10, 14), 0.99));
  const double rho = SpectralRadius(sys.A + sys.B * pr.W0);
  EXPECT_LT(rho, 1.0);
  EXPECT_GT(rho, 0.9);  // a deliberately poor design: docs/method.md §4 quotes ρ ≈ 0.98
}

// The nominal model of §4 (M +40 %, mp −40 %, l +30 %, I +50 %, b_f −50 %) and W0 = its
// discounted-LQR gain for the paper's cost Q = diag(1, 10, 1, 10, 2 I), R = 2 I, with the true b.
TEST(NominalW0, IsTheLqrGainOfTheStatedNominalModel) {
  const CartPoleParams t;
  const CartPoleParams nom = NominalCartPole(t);
  EXPECT_DOUBLE_EQ(nom.M, 0.7);
  EXPECT_DOUBLE_EQ(nom.mp, 0.12);
  EXPECT_DOUBLE_EQ(nom.l, 0.39);
  EXPECT_DOUBLE_EQ(nom.I, 0.009);
  EXPECT_DOUBLE_EQ(nom.bf, 0.05);
  EXPECT_DOUBLE_EQ(nom.g, t.g);

  Config s;
  s.Set("plant", "cartpole");
  Rng rng(s.values.seed);
  const Problem pr = BuildProblem(Resolved(s), rng);
  ASSERT_EQ(pr.settings.W0, InitialPolicy::kNominal);
  CartPoleParams by_hand;
  by_hand.M = 0.7;
  by_hand.mp = 0.12;
  by_hand.l = 0.39;
  by_hand.I = 0.009;
  by_hand.bf = 0.05;
  const AugmentedSystem sys = Augment(DiscretizeEuler(CartPoleContinuous(by_hand), 0.1), pr.b, 0.1);
  MatrixXd Q = MatrixXd::Zero(14, 14);
  Q.diagonal() << 1, 10, 1, 10, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2;
  const MatrixXd R = 2.0 * MatrixXd::Identity(10, 10);
  EXPECT_TRUE(CompareMatrices(pr.W0, DiscountedDare(sys.A, sys.B, Q, R, 0.99).W, 1e-10, true));
}

// The task check (docs/method.md §4) needs both bounds: |θ| ≤ 10° at every step and |θ_T| ≤ 0.5°
// at the end. Under the optimal W* from 5° both hold; from 12° W* brings the pole back up (the end
// bound holds) but it was beyond 10°; over a 3-step episode it stays within 10° but has not settled.
TEST(CartPoleTask, NeedsBothBounds) {
  const Problem pr = PaperProblem("cartpole");
  const MatrixXd W = OptimalW(pr);
  auto plant = MakeLinearPlant(pr);
  const TaskOutcome ok = RunTaskCheck(pr, *plant, W, 5.0);
  EXPECT_FALSE(ok.diverged);
  EXPECT_LE(ok.max_abs_theta_deg, kCartPoleMaxAngleDeg);
  EXPECT_LE(ok.final_error, kCartPoleFinalAngleDeg);
  EXPECT_TRUE(ok.success);
  const TaskOutcome wide = RunTaskCheck(pr, *plant, W, 12.0);
  EXPECT_GE(wide.max_abs_theta_deg, 12.0 - 1e-9);
  EXPECT_LE(wide.final_error, kCartPoleFinalAngleDeg);
  EXPECT_FALSE(wide.success) << "beyond 10° on the way";
  Problem brief = pr;
  brief.settings.T = 3;
  const TaskOutcome early = RunTaskCheck(brief, *plant, W, 5.0);
  EXPECT_LE(early.max_abs_theta_deg, kCartPoleMaxAngleDeg);
  EXPECT_GT(early.final_error, kCartPoleFinalAngleDeg);
  EXPECT_FALSE(early.success) << "not settled at the end";
}

// On MuJoCo the defaults follow docs/method.md §6: the paper's W0, the looser stop rule, and with
// a recovery strategy the small-signal exploration.
TEST(CartPoleDefaults, MujocoBackendDefaults) {
  Config c;
  c.Set("plant", "cartpole");
  c.Set("backend", "mujoco");
  const Settings s = Resolved(c);
  EXPECT_EQ(s.W0, InitialPolicy::kPaper);
  EXPECT_EQ(s.tol, kMujocoTol);
  EXPECT_EQ(s.theta0_max_deg, 10.0);
  EXPECT_EQ(s.sigma2, 0.01);
  c.Set("strategy", "anneal");
  const Settings a = Resolved(c);
  EXPECT_EQ(a.theta0_max_deg, kMujocoSmallSignalTheta0Deg);
  EXPECT_EQ(a.sigma2, kMujocoSmallSignalSigma2);
}

TEST(CartPoleDefaults, GivenKeysWinOverTheDefaults) {
  Config c;
  c.Set("plant", "cartpole");
  c.Set("backend", "mujoco");
  c.Set("strategy", "anneal");
  c.Set("sigma2", 0.5);
  c.Set("theta0_max", 3.0);
  c.Set("W0", "zero");
  const Settings s = Resolved(c);
  EXPECT_EQ(s.sigma2, 0.5);
  EXPECT_EQ(s.theta0_max_deg, 3.0);
  EXPECT_EQ(s.W0, InitialPolicy::kZero);
}

TEST(CartPoleDefaults, LesioningEveryUnitIsRefused) {
  Config c;
  c.Set("plant", "cartpole");
  c.Set("n", 3);
  c.Set("lesion", {{"units", {0, 1, 2}}, {"at", 0}});
  try {
    Resolved(c);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("lesioning all 3 units"), std::string::npos) << e.what();
  }
}

TEST(CartPoleDefaults, ThetaRangeIsChecked) {
  Config c;
  c.Set("plant", "cartpole");
  // Past the key's reader (which refuses 180 too, config_keys_test.cc): the plant's own check.
  c.values.theta0_max_deg = 180.0;
  c.given.insert("theta0_max");
  EXPECT_THROW(Resolved(c), ConfigError);
}


}  // namespace
}  // namespace epinet
