// Rollouts into the transition buffer (learning/transitions.h): how a cut rollout is reported.
// The plant is the scalar map Ω' = 2Ω + u from Ω_0 = 1 with W = 0 and noise far below round-off,
// so Ω_t = 2^t exactly.
#include "epinet/learning/transitions.h"

#include <gtest/gtest.h>

#include <string>

namespace epinet {
namespace {

class Doubling final : public Plant {
 public:
  int state_dim() const override { return 1; }
  int input_dim() const override { return 1; }
  void Reset(const Eigen::VectorXd& Omega0) override { x_ = Omega0; }
  const Eigen::VectorXd& Step(const Eigen::VectorXd& u) override {
    x_ = 2.0 * x_ + u;
    return x_;
  }
  const Eigen::VectorXd& state() const override { return x_; }
  void SetLesion(const std::vector<int>&) override {}

 private:
  Eigen::VectorXd x_ = Eigen::VectorXd::Ones(1);
};

struct Rollouts {
  Doubling plant;
  CostWeights cost{Eigen::MatrixXd::Identity(1, 1), Eigen::MatrixXd::Identity(1, 1)};
  InitialStateDistribution D{Eigen::VectorXd::Ones(1), Eigen::VectorXd::Zero(1)};
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(1, 1);
  TransitionBuffer buf{1, 1};
  Rng rng{1};
  RolloutOutcome Run(const RolloutRequest& req) { return CollectRollouts(plant, cost, D, W, req, rng, buf); }
};

// Ten steps in one rollout, cut when the state passes 8 (step 3: Ω_4 = 16) by `how`.
RolloutRequest CutAtStep3(const char* how) {
  PolicyIterationSettings ps;
  ps.sigma2 = 1e-300;  // ε ~ 1e-150: lost in 2Ω + ε
  if (std::string(how) == "fell") ps.fell = [](const Eigen::VectorXd& x) { return x(0) > 8.0; };
  if (std::string(how) == "diverged") ps.divergence_bound = 8.0;
  RolloutRequest req = RolloutRequestFor(ps, 10, 10);
  req.cut_is_fatal = true;
  return req;
}

TEST(CollectRollouts, AFallIsNotGrowth) {
  Rollouts s;
  EXPECT_FALSE(s.Run(CutAtStep3("fell")).grew);
}

TEST(CollectRollouts, DivergenceIsGrowth) {
  Rollouts s;
  EXPECT_TRUE(s.Run(CutAtStep3("diverged")).grew);
}

TEST(CollectRollouts, TheCutTransitionIsNotRecorded) {
  Rollouts s;
  s.Run(CutAtStep3("fell"));
  EXPECT_EQ(s.buf.size(), 3);
}

TEST(CollectRollouts, MessageNamesTheCutStepAndRollout) {
  Rollouts s;
  EXPECT_EQ(s.Run(CutAtStep3("diverged")).message, "state norm 16 exceeded the bound 8 at step 3 of rollout 0");
}

TEST(CollectRollouts, GrowthCutIsRelativeToTheInitialSize) {
  Rollouts s;
  RolloutRequest req = CutAtStep3("none");
  req.growth_cut = 4.0;  // × max(scale, ‖Ω_0‖) = 4: cut at Ω_3 = 8, step 2
  EXPECT_EQ(s.Run(req).message, "state norm 8 grew past 4 x the initial size at step 2 of rollout 0");
}

}  // namespace
}  // namespace epinet
