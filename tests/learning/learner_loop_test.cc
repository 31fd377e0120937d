// The loop the learner strategies share (learning/learner_loop.h): the stop rule, the lesion
// schedule, the iteration records, the greedy step's failure and the checks that cut an episode.
#include "epinet/learning/learner_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "support/compare.h"

namespace epinet {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using testing::CompareMatrices;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A plant that only records the lesions it was given and reports fixed limit counts.
class LesionRecorder final : public Plant {
 public:
  int state_dim() const override { return 2; }
  int input_dim() const override { return 1; }
  void Reset(const VectorXd& Omega0) override { x_ = Omega0; }
  const VectorXd& Step(const VectorXd&) override { return x_; }
  const VectorXd& state() const override { return x_; }
  void SetLesion(const std::vector<int>& units) override { lesions.push_back(units); }
  LimitCounts limit_counts() const override { return {7, 3}; }
  std::vector<std::vector<int>> lesions;  // every SetLesion call, in order

 private:
  VectorXd x_ = VectorXd::Zero(2);
};

MatrixXd Scalar(double v) { return MatrixXd::Constant(1, 1, v); }

PolicyIterationSettings WithLesion(int at_episode, bool after_convergence) {
  PolicyIterationSettings ps;
  ps.tol = 0.25;
  ps.lesion = LesionSchedule{{0}, at_episode, after_convergence};
  return ps;
}

// ---- the stop rule ‖H_k − H_{k−1}‖_F ≤ tol ‖H_k‖_F ----

TEST(StopRule, FirstHHasNoPredecessor) {
  StopRule rule(0.1);
  EXPECT_TRUE(std::isnan(rule.Accept(Scalar(1.0))));
}

TEST(StopRule, DifferenceIsRelativeToTheNewH) {
  StopRule rule(0.1);
  rule.Accept(Scalar(1.0));
  EXPECT_EQ(rule.Accept(Scalar(4.0)), 0.75);  // |4 − 1| / 4, not / 1
}

TEST(StopRule, ComparesWithTheLastAcceptedH) {
  StopRule rule(0.1);
  rule.Accept(Scalar(1.0));
  rule.Accept(Scalar(2.0));
  EXPECT_EQ(rule.Accept(Scalar(4.0)), 0.5);  // against 2, not 1
}

TEST(StopRule, MetAtTheToleranceItself) {
  EXPECT_TRUE(StopRule(0.5).Met(0.5));
}

TEST(StopRule, NotMetJustAboveTheTolerance) {
  EXPECT_FALSE(StopRule(0.5).Met(std::nextafter(0.5, 1.0)));
}

TEST(StopRule, NeverMetByNaN) {
  EXPECT_FALSE(StopRule(kInf).Met(kNaN));
}

TEST(StopRule, ResetForgetsThePreviousH) {
  StopRule rule(0.1);
  rule.Accept(Scalar(1.0));
  rule.Reset();
  EXPECT_TRUE(std::isnan(rule.Accept(Scalar(1.0))));
}

// ---- the lesion schedule ----

TEST(LesionScheduler, StartsThePlantIntact) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, LesionSchedule{{0}, 3, false});
  EXPECT_EQ(plant.lesions, std::vector<std::vector<int>>(1));  // one call, no unit
}

TEST(LesionScheduler, NothingAppliesBeforeItsEpisode) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, LesionSchedule{{0}, 3, false});
  for (int k = 0; k < 3; ++k) EXPECT_FALSE(lesion.BeforeEpisode(k)) << "episode " << k;
}

TEST(LesionScheduler, AppliesBeforeItsEpisode) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, LesionSchedule{{0}, 3, false});
  for (int k = 0; k < 3; ++k) lesion.BeforeEpisode(k);
  EXPECT_TRUE(lesion.BeforeEpisode(3));
}

TEST(LesionScheduler, ReportsTheFirstLesionedEpisode) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, LesionSchedule{{0}, 3, false});
  for (int k = 0; k <= 5; ++k) lesion.BeforeEpisode(k);
  EXPECT_EQ(lesion.lesion_episode(), 3);
}

TEST(LesionScheduler, ZerosTheScheduledUnitsOnce) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, LesionSchedule{{1, 4}, 0, false});
  for (int k = 0; k <= 5; ++k) lesion.BeforeEpisode(k);
  EXPECT_EQ(plant.lesions, (std::vector<std::vector<int>>{{}, {1, 4}}));
}

TEST(LesionScheduler, PendingLesionKeepsTheRunGoingAtTheStopRule) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, LesionSchedule{{0}, 3, false});
  lesion.BeforeEpisode(0);
  EXPECT_EQ(lesion.StopRuleMet(0), LoopStep::kContinue);
}

TEST(LesionScheduler, AfterConvergenceNeverAppliesBeforeAnEpisode) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, LesionSchedule{{0}, 0, true});
  for (int k = 0; k <= 5; ++k) EXPECT_FALSE(lesion.BeforeEpisode(k)) << "episode " << k;
}

TEST(LesionScheduler, AfterConvergenceAppliesAtTheStopRule) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, LesionSchedule{{0}, 0, true});
  EXPECT_EQ(lesion.StopRuleMet(4), LoopStep::kLesioned);
}

TEST(LesionScheduler, AfterConvergenceLesionsFromTheNextEpisode) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, LesionSchedule{{0}, 0, true});
  lesion.StopRuleMet(4);
  EXPECT_EQ(lesion.lesion_episode(), 5);
}

TEST(LesionScheduler, StopRuleAfterTheLesionConverges) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, LesionSchedule{{0}, 0, true});
  lesion.StopRuleMet(4);
  EXPECT_EQ(lesion.StopRuleMet(9), LoopStep::kConverged);
}

TEST(LesionScheduler, WithoutScheduleTheStopRuleConverges) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, std::nullopt);
  EXPECT_EQ(lesion.StopRuleMet(0), LoopStep::kConverged);
}

TEST(LesionScheduler, WithoutScheduleNothingIsLesioned) {
  LesionRecorder plant;
  LesionScheduler lesion(plant, std::nullopt);
  lesion.BeforeEpisode(0);
  EXPECT_FALSE(lesion.lesioned());
}

// ---- the loop's bookkeeping ----

TEST(LearnerLoop, StartsWithTheUnfinishedMessage) {
  LesionRecorder plant;
  LearnerLoop loop(plant, PolicyIterationSettings{}, "unfinished");
  EXPECT_EQ(loop.result().message, "unfinished");
}

TEST(LearnerLoop, RecordCountsTheIteration) {
  LesionRecorder plant;
  LearnerLoop loop(plant, PolicyIterationSettings{}, "");
  loop.Begin(3);
  loop.Record(0.9, MatrixXd::Ones(1, 2));
  EXPECT_EQ(loop.result().iterations, 4);
}

TEST(LearnerLoop, RecordCarriesThePolicyInUse) {
  LesionRecorder plant;
  LearnerLoop loop(plant, PolicyIterationSettings{}, "");
  loop.Begin(3);
  const MatrixXd W = (MatrixXd(1, 2) << 1.5, -2.0).finished();
  EXPECT_TRUE(CompareMatrices(loop.Record(0.9, W).W, W, 0));
}

TEST(LearnerLoop, RecordIsMarkedLesionedFromTheLesionedEpisode) {
  LesionRecorder plant;
  LearnerLoop loop(plant, WithLesion(1, false), "");
  std::vector<bool> lesioned;
  for (int k = 0; k < 3; ++k) {
    loop.Begin(k);
    lesioned.push_back(loop.Record(0.9, MatrixXd::Ones(1, 2)).lesioned);
  }
  EXPECT_EQ(lesioned, (std::vector<bool>{false, true, true}));
}

TEST(LearnerLoop, CommitKeepsThePlantsLimitCounts) {
  LesionRecorder plant;
  LearnerLoop loop(plant, PolicyIterationSettings{}, "");
  loop.Begin(0);
  loop.Commit(loop.Record(0.9, MatrixXd::Ones(1, 2)));
  EXPECT_EQ(loop.result().history.back().limits_total.ctrl_clamped, 7);
}

TEST(LearnerLoop, KeepContinuesAboveTheTolerance) {
  LesionRecorder plant;
  LearnerLoop loop(plant, PolicyIterationSettings{}, "");
  loop.Begin(0);
  IterationRecord rec = loop.Record(0.9, MatrixXd::Ones(1, 2));
  rec.dH_rel = std::nextafter(PolicyIterationSettings{}.tol, 1.0);
  EXPECT_EQ(loop.Keep(std::move(rec)), LoopStep::kContinue);
}

TEST(LearnerLoop, KeepConvergesAtTheTolerance) {
  LesionRecorder plant;
  LearnerLoop loop(plant, PolicyIterationSettings{}, "");
  loop.Begin(0);
  IterationRecord rec = loop.Record(0.9, MatrixXd::Ones(1, 2));
  rec.dH_rel = PolicyIterationSettings{}.tol;
  EXPECT_EQ(loop.Keep(std::move(rec)), LoopStep::kConverged);
}

// Runs iterations whose learned H are `Hs`, through Begin/Record/Accept/Keep; returns the
// dH_rel of each.
std::vector<double> RunOn(LearnerLoop& loop, const std::vector<double>& Hs) {
  std::vector<double> dH;
  for (int k = 0; k < static_cast<int>(Hs.size()); ++k) {
    loop.Begin(k);
    IterationRecord rec = loop.Record(0.9, MatrixXd::Ones(1, 2));
    rec.H = Scalar(Hs[k]);
    rec.dH_rel = loop.stop_rule().Accept(rec.H);
    dH.push_back(rec.dH_rel);
    loop.Keep(std::move(rec));
  }
  return dH;
}

// A lesion at convergence does not reset the stop rule: the first lesioned H is compared with
// the last intact one (|2 − 1| / 2), so the run cannot stop on it.
TEST(LearnerLoop, LesionAtConvergenceKeepsThePreviousH) {
  LesionRecorder plant;
  LearnerLoop loop(plant, WithLesion(0, true), "");
  const std::vector<double> dH = RunOn(loop, {1.0, 1.0, 2.0});  // met at k = 1: lesioned from k = 2
  EXPECT_EQ(dH[2], 0.5);
}

TEST(LearnerLoop, LesionAtAnEpisodeKeepsThePreviousH) {
  LesionRecorder plant;
  LearnerLoop loop(plant, WithLesion(2, false), "");
  const std::vector<double> dH = RunOn(loop, {1.0, 4.0, 2.0});
  EXPECT_EQ(dH[2], 1.0);  // |2 − 4| / 2
}

TEST(LearnerLoop, FinishReportsTheLesionEpisode) {
  LesionRecorder plant;
  LearnerLoop loop(plant, WithLesion(0, true), "");
  RunOn(loop, {1.0, 1.0, 2.0});
  EXPECT_EQ(loop.Finish(MatrixXd::Ones(1, 2)).lesion_episode, 2);
}

TEST(LearnerLoop, FailKeepsTheRecord) {
  LesionRecorder plant;
  LearnerLoop loop(plant, PolicyIterationSettings{}, "");
  loop.Begin(0);
  loop.Fail(loop.Record(0.9, MatrixXd::Ones(1, 2)), LearnStatus::kRankDeficient, "rank");
  EXPECT_EQ(loop.result().history.size(), 1u);
}

TEST(LearnerLoop, FailSetsTheStatus) {
  LesionRecorder plant;
  LearnerLoop loop(plant, PolicyIterationSettings{}, "");
  loop.Begin(0);
  loop.Fail(loop.Record(0.9, MatrixXd::Ones(1, 2)), LearnStatus::kRankDeficient, "rank");
  EXPECT_EQ(loop.result().status, LearnStatus::kRankDeficient);
}

MatrixXd IndefiniteH22() { return (MatrixXd(3, 3) << 4, 1, 2, 1, 5, 3, 2, 3, -1).finished(); }

TEST(LearnerLoop, ImproveEndsTheRunAsDivergedOnAnIndefiniteH22) {
  LesionRecorder plant;
  LearnerLoop loop(plant, PolicyIterationSettings{}, "");
  loop.Begin(0);
  IterationRecord rec = loop.Record(0.9, MatrixXd::Ones(1, 2));
  rec.H = IndefiniteH22();
  loop.Improve(rec, "episode 0: ");
  EXPECT_EQ(loop.result().status, LearnStatus::kDiverged);
}

TEST(LearnerLoop, ImproveMeasuresTheStepAgainstThePreviousH) {
  LesionRecorder plant;
  LearnerLoop loop(plant, PolicyIterationSettings{}, "");
  loop.stop_rule().Accept(MatrixXd::Identity(3, 3));
  loop.Begin(1);
  IterationRecord rec = loop.Record(0.9, MatrixXd::Ones(1, 2));
  rec.H = 2.0 * MatrixXd::Identity(3, 3);
  ASSERT_TRUE(loop.Improve(rec, ""));
  EXPECT_EQ(rec.dH_rel, 0.5);
}

TEST(LearnerLoop, FinishReturnsTheFinalPolicy) {
  LesionRecorder plant;
  LearnerLoop loop(plant, PolicyIterationSettings{}, "");
  const MatrixXd W = (MatrixXd(1, 2) << 0.5, 3.0).finished();
  EXPECT_TRUE(CompareMatrices(loop.Finish(W).W, W, 0));
}

// ---- the greedy step ----

TEST(ImprovePolicy, TakesTheGreedyPolicy) {
  IterationRecord rec;
  rec.H = (MatrixXd(3, 3) << 4, 1, 2, 1, 5, 3, 2, 3, 4).finished();  // H22 = 4, H21 = [2 3]
  ASSERT_TRUE(ImprovePolicy(rec, 1));
  EXPECT_TRUE(CompareMatrices(rec.W_next, (MatrixXd(1, 2) << -0.5, -0.75).finished(), 1e-15));
}

TEST(ImprovePolicy, RefusesAnIndefiniteH22) {
  IterationRecord rec;
  rec.H = IndefiniteH22();
  std::string why;
  EXPECT_FALSE(ImprovePolicy(rec, 1, &why));
}

TEST(ImprovePolicy, SaysWhyItRefused) {
  IterationRecord rec;
  rec.H = IndefiniteH22();
  std::string why;
  ImprovePolicy(rec, 1, &why);
  EXPECT_NE(why.find("H22"), std::string::npos) << why;
}

// ---- the checks that cut an episode short ----

struct CutCase {
  const char* name;
  VectorXd Omega;
  double growth_limit;
  bool fell;
  StateCut cut;
};

class CheckStateTable : public ::testing::TestWithParam<CutCase> {};

// Divergence bound 5 throughout; ‖(3, 4)‖ = 5 exactly.
TEST_P(CheckStateTable, Cut) {
  const CutCase& c = GetParam();
  const auto fell = [&](const VectorXd&) { return c.fell; };
  EXPECT_EQ(CheckState(c.Omega, 5.0, fell, c.growth_limit).cut, c.cut);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CheckStateTable,
    ::testing::Values(CutCase{"inside", VectorXd::Constant(2, 1.0), kInf, false, StateCut::kNone},
                      CutCase{"at_the_bound", (VectorXd(2) << 3, 4).finished(), kInf, false, StateCut::kNone},
                      CutCase{"past_the_bound", (VectorXd(2) << 3, 4.1).finished(), kInf, false, StateCut::kDiverged},
                      CutCase{"nan", (VectorXd(2) << kNaN, 0).finished(), kInf, false, StateCut::kDiverged},
                      CutCase{"infinite", (VectorXd(2) << kInf, 0).finished(), kInf, false, StateCut::kDiverged},
                      CutCase{"past_the_growth_limit", VectorXd::Constant(2, 2.0), 2.0, false, StateCut::kGrew},
                      CutCase{"diverged_before_grew", VectorXd::Constant(2, 9.0), 2.0, true, StateCut::kDiverged},
                      CutCase{"fell", VectorXd::Constant(2, 1.0), kInf, true, StateCut::kFell},
                      CutCase{"grew_before_fell", VectorXd::Constant(2, 2.0), 2.0, true, StateCut::kGrew}),
    [](const ::testing::TestParamInfo<CutCase>& info) { return std::string(info.param.name); });

TEST(CheckState, NoFellTestNeverFalls) {
  EXPECT_EQ(CheckState(VectorXd::Constant(2, 1.0), 5.0, nullptr).cut, StateCut::kNone);
}

struct MessageCase {
  const char* name;
  StateCut cut;
  const char* message;
};

class DescribeCutTable : public ::testing::TestWithParam<MessageCase> {};

TEST_P(DescribeCutTable, Message) {
  const MessageCase& c = GetParam();
  EXPECT_EQ(DescribeCut(StateCheck{c.cut, 12.5}, 10.0, 3.0), c.message);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, DescribeCutTable,
    ::testing::Values(MessageCase{"diverged", StateCut::kDiverged, "state norm 12.5 exceeded the bound 10"},
                      MessageCase{"grew", StateCut::kGrew, "state norm 12.5 grew past 3 x the initial size"},
                      MessageCase{"fell", StateCut::kFell, "the task failed (fell)"}),
    [](const ::testing::TestParamInfo<MessageCase>& info) { return std::string(info.param.name); });

// ---- the observer (PolicyIterationSettings::observer) ----

TEST(LearnerLoop, ObserverSeesEachCommittedRecord) {
  LesionRecorder plant;
  PolicyIterationSettings ps;
  std::vector<int> seen;
  ps.observer = [&](const IterationRecord& r) {
    seen.push_back(r.k);
    return true;
  };
  LearnerLoop loop(plant, ps, "");
  for (int k = 0; k < 3; ++k) {
    loop.Begin(k);
    loop.Commit(loop.Record(0.9, MatrixXd::Ones(1, 2)));
  }
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2}));
  EXPECT_FALSE(loop.stopped());
}

TEST(LearnerLoop, ObserverReturningFalseStopsTheRun) {
  LesionRecorder plant;
  PolicyIterationSettings ps;
  int calls = 0;
  ps.observer = [&](const IterationRecord&) { return ++calls < 2; };
  LearnerLoop loop(plant, ps, "unfinished");
  for (int k = 0; k < 4 && !loop.stopped(); ++k) {
    loop.Begin(k);
    loop.Commit(loop.Record(0.9, MatrixXd::Ones(1, 2)));
  }
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(loop.result().status, LearnStatus::kStopped);
  EXPECT_EQ(loop.result().message, "stopped by the caller after 2 episodes");
}

TEST(LearnerLoop, ConvergenceInTheStoppingIterationWins) {
  LesionRecorder plant;
  PolicyIterationSettings ps;
  ps.observer = [](const IterationRecord&) { return false; };
  LearnerLoop loop(plant, ps, "");
  loop.Begin(0);
  IterationRecord rec = loop.Record(0.9, MatrixXd::Ones(1, 2));
  rec.dH_rel = ps.tol;
  EXPECT_EQ(loop.Keep(std::move(rec)), LoopStep::kConverged);
  EXPECT_TRUE(loop.stopped());
}

TEST(LearnStatus, StoppedHasItsName) { EXPECT_STREQ(ToString(LearnStatus::kStopped), "stopped"); }

}  // namespace
}  // namespace epinet
