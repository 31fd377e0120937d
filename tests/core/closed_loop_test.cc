// The one closed-loop episode (core/closed_loop.h) on a scalar plant ω_{t+1} = a ω_t + u_t with
// u = w ω, so ω_t = (a + w)^t ω_0 and every claim has a closed form.
#include "epinet/core/closed_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace epinet {
namespace {

class ScalarPlant final : public Plant {
 public:
  explicit ScalarPlant(double a) : a_(a), x_(1) {}
  int state_dim() const override { return 1; }
  int input_dim() const override { return 1; }
  void Reset(const Eigen::VectorXd& x0) override {
    x_ = x0;
    ++resets;
  }
  const Eigen::VectorXd& Step(const Eigen::VectorXd& u) override {
    x_(0) = a_ * x_(0) + u(0);
    return x_;
  }
  const Eigen::VectorXd& state() const override { return x_; }
  void SetLesion(const std::vector<int>&) override {}
  int resets = 0;

 private:
  double a_;
  Eigen::VectorXd x_;
};

Eigen::MatrixXd Gain(double w) { return Eigen::MatrixXd::Constant(1, 1, w); }
Eigen::VectorXd State(double x) { return Eigen::VectorXd::Constant(1, x); }

TEST(ClosedLoop, RunsTheGivenStepsFromTheGivenStart) {
  ScalarPlant plant(1.0);
  ClosedLoopOptions o;
  o.steps = 5;
  const ClosedLoopResult r = RunClosedLoop(plant, Gain(-0.5), State(2.0), o);  // ω_t = 2 · 0.5^t
  EXPECT_EQ(plant.resets, 1);
  EXPECT_EQ(r.steps, 5);
  EXPECT_FALSE(r.diverged);
  EXPECT_FALSE(r.stopped);
  EXPECT_DOUBLE_EQ(r.Omega(0), 2.0 * std::pow(0.5, 5));
}

TEST(ClosedLoop, CostIsTheSumOfTheStageCostsBeforeEachStep) {
  // c_t = q ω_t² + r (w ω_t)² for t = 0 … T−1 (the state after the last step is not charged).
  ScalarPlant plant(1.0);
  CostWeights cost{Eigen::MatrixXd::Constant(1, 1, 3.0), Eigen::MatrixXd::Constant(1, 1, 2.0)};
  ClosedLoopOptions o;
  o.steps = 4;
  o.cost = &cost;
  const double w = -0.5, x0 = 2.0;
  double expected = 0;
  for (int t = 0; t < 4; ++t) {
    const double x = x0 * std::pow(1.0 + w, t);
    expected += 3.0 * x * x + 2.0 * (w * x) * (w * x);
  }
  EXPECT_DOUBLE_EQ(RunClosedLoop(plant, Gain(w), State(x0), o).cost, expected);
}

TEST(ClosedLoop, ObserverSeesTheStartAndEveryStateInOrder) {
  ScalarPlant plant(1.0);
  ClosedLoopOptions o;
  o.steps = 3;
  std::vector<std::pair<int, double>> seen;
  o.observe = [&](int t, const Eigen::VectorXd& x) { seen.push_back({t, x(0)}); };
  RunClosedLoop(plant, Gain(1.0), State(1.0), o);  // ω_t = 2^t
  const std::vector<std::pair<int, double>> expected = {{0, 1.0}, {1, 2.0}, {2, 4.0}, {3, 8.0}};
  EXPECT_EQ(seen, expected);
}

TEST(ClosedLoop, PassingTheBoundIsADivergenceAndThatStateIsNotObserved) {
  ScalarPlant plant(1.0);
  ClosedLoopOptions o;
  o.steps = 10;
  o.divergence_bound = 5.0;
  int observed = 0;
  o.observe = [&](int, const Eigen::VectorXd&) { ++observed; };
  const ClosedLoopResult r = RunClosedLoop(plant, Gain(1.0), State(1.0), o);  // 1, 2, 4, 8 > 5
  EXPECT_TRUE(r.diverged);
  EXPECT_EQ(r.steps, 3);
  EXPECT_DOUBLE_EQ(r.Omega(0), 8.0);
  EXPECT_EQ(observed, 3);  // the start, 2 and 4
}

TEST(ClosedLoop, ANonFiniteStateIsADivergence) {
  ScalarPlant plant(INFINITY);
  ClosedLoopOptions o;
  o.steps = 10;
  const ClosedLoopResult r = RunClosedLoop(plant, Gain(0.0), State(1.0), o);
  EXPECT_TRUE(r.diverged);
  EXPECT_EQ(r.steps, 1);
}

TEST(ClosedLoop, StopRuleEndsTheEpisodeAfterTheStateItJudged) {
  ScalarPlant plant(1.0);
  ClosedLoopOptions o;
  o.steps = 10;
  o.stop = [](const Eigen::VectorXd& x) { return x(0) >= 4.0; };
  const ClosedLoopResult r = RunClosedLoop(plant, Gain(1.0), State(1.0), o);
  EXPECT_TRUE(r.stopped);
  EXPECT_FALSE(r.diverged);
  EXPECT_EQ(r.steps, 2);
  EXPECT_DOUBLE_EQ(r.Omega(0), 4.0);
}

TEST(ClosedLoop, StopRuleIsNotAskedAboutTheStart) {
  ScalarPlant plant(1.0);
  ClosedLoopOptions o;
  o.steps = 2;
  o.stop = [](const Eigen::VectorXd& x) { return x(0) >= 1.0; };  // true at the start already
  EXPECT_EQ(RunClosedLoop(plant, Gain(0.0), State(1.0), o).steps, 1);
}

}  // namespace
}  // namespace epinet
