// The generic MJCF plant (docs/method.md §9): models of our own under tests/data/mjcf/, each
// learned with the defaults (discount annealing from W0 = 0, small-signal data) to the optimum of
// MuJoCo's discrete linearisation at the model's operating point, with the generic task check;
// the operating point against analytic equilibria; limit activity counted and named; bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "epinet/backends/mujoco_backend.h"
#include "epinet/core/math.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/jobs/linearize_job.h"
#include "epinet/jobs/joint_gap_job.h"
#include "epinet/plants/mjcf.h"
#include "epinet/plants/resolve.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"
#include "support/mujoco_fixture.h"
#include "support/process.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;
using mjtest::MujocoTest;
using mjtest::TestDataPath;

std::string Model(const std::string& name) { return TestDataPath("mjcf/" + name + ".xml"); }

Settings MjcfSettings(const std::string& name, json extra = json::object()) {
  extra["plant"] = "mjcf";
  extra["model"] = Model(name);
  return Resolve(ConfigFromJson(extra));
}

class MjcfLearn : public MujocoTest {};

struct Case {
  const char* model;
  const char* keyframe;
};

class MjcfDefaults : public MujocoTest, public ::testing::WithParamInterface<Case> {};

// With defaults every test model converges to within 1e-4 of W* (measured 1e-12 … 1e-6) and
// returns to its operating point without touching a limit.
TEST_P(MjcfDefaults, ConvergesToTheLinearisationsOptimumWithTaskSuccess) {
  json extra = json::object();
  if (*GetParam().keyframe) extra["keyframe"] = GetParam().keyframe;
  const Settings s = MjcfSettings(GetParam().model, extra);
  EXPECT_EQ(s.backend, BackendKind::kMujoco);
  EXPECT_EQ(s.strategy.kind, Strategy::kAnneal);
  EXPECT_EQ(s.W0, InitialPolicy::kZero);
  const LearnReport r = RunLearn(s);
  EXPECT_EQ(r.learn.status, LearnStatus::kConverged) << r.learn.message;
  EXPECT_EQ(r.problem.reference_name, "mujoco_discrete");
  EXPECT_LE(r.W_rel_err, 1e-4);
  EXPECT_TRUE(r.task.success) << "final error " << r.task.final_error << ", limit steps " << r.task.limit_steps;
  EXPECT_LE(r.task.final_error, kMjcfTaskFinalFraction);
  EXPECT_EQ(r.limits.ctrl_clamped + r.limits.joint_limit, 0);
  EXPECT_LE(r.problem.backend_info["operating_point"]["qacc_residual"].get<double>(), kEquilibriumTol);
}

INSTANTIATE_TEST_SUITE_P(Models, MjcfDefaults,
                         ::testing::Values(Case{"off_axis_pole", ""}, Case{"tendon_pointmass", ""},
                                           Case{"cart_two_poles", ""}, Case{"elbow_arm", ""},
                                           Case{"rk4_pendulum", ""}, Case{"flipped_axis", ""},
                                           Case{"lift", "hover"}, Case{"elbow_acrobot", ""},
                                           Case{"held_arm", ""}, Case{"tilted_double_pole", ""},
                                           Case{"arm_and_spinner", ""}),
                         [](const auto& info) { return std::string(info.param.model); });

TEST_F(MjcfLearn, DefaultsFollowTheMappedJoints) {
  const Settings s = MjcfSettings("cart_two_poles");
  EXPECT_EQ(s.m(), 3);
  EXPECT_EQ(s.actuator_count, 1);
  EXPECT_EQ(s.state_dim(), 16);
  EXPECT_GE(s.T, s.feature_count());
  EXPECT_EQ(s.cost_qpos[0], kMjcfSlideWeight);
  EXPECT_EQ(s.cost_qpos[1], kMjcfHingeWeight);
  EXPECT_EQ(s.initial_spread[2], kMjcfHingeSpread);
  const Settings t = MjcfSettings("cart_two_poles", {{"cost", {{"qpos", {1, 2, 3}}, {"u", 0.5}}}});
  EXPECT_EQ(t.cost_qpos[2], 3.0);
  EXPECT_EQ(t.cost_u[9], 0.5);
  EXPECT_THROW(MjcfSettings("cart_two_poles", {{"cost", {{"qpos", {1, 2}}}}}), ConfigError);
  EXPECT_THROW(MjcfSettings("cart_two_poles", {{"initial_spread", -1}}), ConfigError);
  // The presets do not take the generic plant's keys.
  EXPECT_THROW(Resolve(ConfigFromJson({{"plant", "cartpole"}, {"keyframe", "x"}})), ConfigError);
}

// qpos0 of the off-axis pole is not an equilibrium: the centre of mass (0.5 mm off the axis,
// 0.5 m up) must sit above the hinge, θ* = atan(0.0005 / 0.5) about −y; the cart stays put.
TEST_F(MjcfLearn, OperatingPointIsTheAnalyticEquilibrium) {
  const MjModelPtr model = LoadMujocoModel(Model("off_axis_pole"));
  const OperatingPoint start = StartingPoint(model.get(), "");
  const OperatingPoint op = FindEquilibrium(model.get(), start, {0});
  EXPECT_GT(op.given_residual, 1e-3);
  EXPECT_FALSE(op.was_equilibrium());
  EXPECT_NEAR(op.qpos(1), std::atan(0.0005 / 0.5), 1e-10);
  EXPECT_NEAR(op.qpos(0), 0.0, 1e-15);
  EXPECT_LE(op.qacc_residual, kEquilibriumTol);
  const LearnReport r = RunLearn(MjcfSettings("off_axis_pole"));
  EXPECT_NEAR(r.problem.backend_info["operating_point"]["qpos"][1].get<double>(), std::atan(0.001), 1e-10);
  // linearize warns and reports the same point.
  const LinearizeReport lr = RunLinearize(Model("off_axis_pole"), {}, {}, 0.1);
  EXPECT_NEAR(lr.op.qpos(1), std::atan(0.001), 1e-10);
  EXPECT_NE(LinearizeReportTable(lr).find("WARNING: the given pose (qpos0) is not an equilibrium"), std::string::npos);
}

TEST_F(MjcfLearn, KeyframeGivesPoseAndHoldingControl) {
  const MjModelPtr model = LoadMujocoModel(Model("lift"));
  const OperatingPoint op = FindEquilibrium(model.get(), StartingPoint(model.get(), "hover"), {0, 1});
  EXPECT_EQ(op.source, "keyframe hover");
  EXPECT_EQ(op.qpos(0), 0.3);
  EXPECT_EQ(op.ctrl(0), 7.5);  // m g = 0.75 · 10 holds it
  EXPECT_TRUE(op.was_equilibrium());
  // The keyframe without its control: the thrust motor is found to hold the pose.
  const OperatingPoint drop = FindEquilibrium(model.get(), StartingPoint(model.get(), "drop"), {0, 1});
  EXPECT_EQ(drop.qpos(0), 0.3);
  EXPECT_NEAR(drop.ctrl(0), 7.5, 1e-9);
  EXPECT_FALSE(drop.was_equilibrium());
  // Without the thrust motor nothing holds it.
  EXPECT_THROW(FindEquilibrium(model.get(), StartingPoint(model.get(), "drop"), {1}), ConfigError);
  EXPECT_THROW(StartingPoint(model.get(), "nope"), ConfigError);
}

// The spinner no actuator reaches leaves the state by default (said in the settings' derivation
// and the summary); named in --joints it is refused. Learn's reference is the one map W* refers
// to (its W*_paper is W*).
TEST_F(MjcfLearn, UnreachableJointLeavesTheStateByDefault) {
  const Settings s = MjcfSettings("arm_and_spinner");
  EXPECT_EQ(s.joints, std::vector<std::string>{"arm"});
  EXPECT_EQ(s.m(), 1);
  EXPECT_EQ(s.derived["joints"]["left_out"], json::array({"spinner"}));
  try {
    MjcfSettings("arm_and_spinner", {{"joints", {"arm", "spinner"}}});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot reach joint(s) \"spinner\""), std::string::npos) << e.what();
  }
  const LearnReport r = RunLearn(s);
  EXPECT_EQ(r.learn.status, LearnStatus::kConverged) << r.learn.message;
  EXPECT_EQ(r.W_rel_err_paper, r.W_rel_err);
  EXPECT_NE(LearnSummary(r).find("derived    joints = [arm]"), std::string::npos) << LearnSummary(r);
}

// The derived keys yield to given ones; what was derived is recorded with its reason.
TEST_F(MjcfLearn, DerivedDefaultsYieldToGivenKeys) {
  const Settings d = MjcfSettings("elbow_acrobot");
  ASSERT_TRUE(d.derived.contains("dt"));
  EXPECT_EQ(d.dt, d.derived["dt"]["value"].get<double>());
  EXPECT_EQ(d.dt, 0.05);  // its faster unstable mode grows by more than 1.5 in 0.075 s (3 timesteps)
  EXPECT_EQ(d.sigma2, d.derived["sigma2"]["value"].get<double>());
  const Settings g = MjcfSettings("elbow_acrobot", {{"dt", 0.1}, {"sigma2", 1e-9}});
  EXPECT_EQ(g.dt, 0.1);
  EXPECT_EQ(g.sigma2, 1e-9);
  EXPECT_FALSE(g.derived.contains("dt"));
  EXPECT_FALSE(g.derived.contains("sigma2"));
}

// Exploration far beyond the small-signal regime: every rollout is cut, annealing drives the
// discount down, and the run says which settings would help (with the values it used).
TEST_F(MjcfLearn, DrivenDownDiscountIsExplainedWithTheSettingThatHelps) {
  const LearnReport r = RunLearn(MjcfSettings("held_arm", {{"sigma2", 1.0}, {"max_iter", 5}}));
  const json j = LearnResultJson(r);
  ASSERT_GT(j["discount_drops"].get<int>(), 0);
  EXPECT_NE(j["advice"].get<std::string>().find("try a smaller sigma2 (now 1, given)"), std::string::npos) << j["advice"];
  EXPECT_NE(LearnSummary(r).find("  ADVICE     the discount was driven down"), std::string::npos);
  const LearnReport ok = RunLearn(MjcfSettings("arm_and_spinner"));
  EXPECT_EQ(LearnResultJson(ok)["discount_drops"].get<int>(), 0);
  EXPECT_FALSE(LearnResultJson(ok).contains("advice"));
}

// The task starts from 2 deg per hinge and 2 cm per slide (half the way to a limited joint's
// range end at most), and result.json records it.
TEST_F(MjcfLearn, TaskPerturbationHasAFixedPhysicalSize) {
  const Settings s = MjcfSettings("tilted_double_pole");
  EXPECT_EQ(s.task_perturbation, (std::vector<double>{0.02, 2 * kDeg, 2 * kDeg}));
  const MjModelPtr m = LoadMujocoModel(Model("tendon_pointmass"));
  const Settings t = MjcfSettings("tendon_pointmass");
  for (int i = 0; i < t.m(); ++i) {
    const double lo = m->jnt_range[2 * i], hi = m->jnt_range[2 * i + 1];
    EXPECT_EQ(t.task_perturbation[i], std::min(0.02, 0.5 * std::min(0.0 - lo, hi - 0.0)));
  }
}

// A hinge axis of the opposite sign is a sign convention, not a physics mismatch.
TEST_F(MjcfLearn, FlippedHingeAxisParityUnderItsSignConvention) {
  const LinearizeReport r = RunLinearize(Model("flipped_axis"), {}, {}, 0.1);
  ASSERT_TRUE(r.paper_continuous.has_value());
  EXPECT_EQ(r.hinge_sign, -1);
  EXPECT_LE((r.L.continuous.Ac - r.paper_continuous->Ac).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LE((r.L.continuous.Bc - r.paper_continuous->Bc).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_NE(LinearizeReportTable(r).find("theta -> -theta"), std::string::npos);
}

// Data past the joint limits and the ctrlrange: counted per iteration, totalled, named.
TEST_F(MjcfLearn, LimitsAreCountedAndNamed) {
  const Settings s = MjcfSettings("tendon_pointmass", {{"initial_spread", 0.4}, {"sigma2", 1.0}, {"max_iter", 3}});
  const LearnReport r = RunLearn(s);
  EXPECT_GT(r.limits.joint_limit, 0);
  EXPECT_GT(r.limits.ctrl_clamped, 0);
  long sum_j = 0, sum_c = 0;
  for (const LimitCounts& c : r.limits_per_iteration) {
    sum_j += c.joint_limit;
    sum_c += c.ctrl_clamped;
  }
  EXPECT_LE(sum_j, r.limits.joint_limit);
  EXPECT_GT(sum_j, 0);
  EXPECT_GT(sum_c, 0);
  ASSERT_FALSE(r.limited_joints.empty());
  EXPECT_TRUE(r.limited_joints[0].first == "root_x" || r.limited_joints[0].first == "root_y");
  ASSERT_FALSE(r.clamped_actuators.empty());
  EXPECT_NE(LearnSummary(r).find("LIMITS"), std::string::npos);
  // The task from a pose beyond the joint range hits the limit and fails.
  EXPECT_FALSE(r.task.success);
  EXPECT_GT(r.task.limit_steps, 0);
}

// The gap of a generic model: on its own linearisation W* returns from every perturbation of
// the grid (a linear closed loop scales); on MuJoCo the basin of the off-axis pole ends before.
TEST_F(MjcfLearn, GapSweepsTheFirstHinge) {
  Config c = ConfigFromJson({{"plant", "mjcf"}, {"model", Model("off_axis_pole")}});
  JointGapSettings g;
  g.points = 12;
  const JointGapResult r = RunJointGap(c, g);
  EXPECT_EQ(r.joint, "hinge");
  EXPECT_EQ(r.unit, "deg");
  EXPECT_EQ(r.rows.size(), 24u);
  EXPECT_EQ(r.summary["basin"]["linearised"].get<double>(), 60.0);
  // The fall rule stops MuJoCo runs only: the linearised rows keep their real values.
  bool mujoco_fell = false;
  for (const JointGapRow& row : r.rows) {
    if (row.plant == "linearised") {
      EXPECT_EQ(row.stopped_by, "") << row.delta;
      EXPECT_TRUE(std::isfinite(row.max_abs_dev)) << row.delta;
      EXPECT_GE(row.max_abs_dev, row.delta);
    } else {
      mujoco_fell = mujoco_fell || row.stopped_by == "fall";
    }
  }
  EXPECT_TRUE(mujoco_fell);
  const double mj = r.summary["basin"]["mujoco"].get<double>();
  EXPECT_GE(mj, 5.0);   // measured 18 deg (grid of 2 deg)
  EXPECT_LT(mj, 60.0);
  g.joint = "nope";
  EXPECT_THROW(RunJointGap(c, g), ConfigError);
}

struct CliRun {
  int status;
  std::string err;
};

class MjcfCli : public MujocoTest {
 protected:
  void SetUp() override {
    MujocoTest::SetUp();
    dir_ = fs::temp_directory_path() /
           ("epinet_mjcf_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    fs::remove_all(dir_);
    MujocoTest::TearDown();
  }
  CliRun Epinet(const std::string& args) {
    const testing_support::Completed r = testing_support::RunWords(EPINET_BINARY, args);
    return {r.status, r.err};
  }
  fs::path dir_;
};

TEST_F(MjcfCli, LearnWithModelOnlyIsTheGenericPlant) {
  const fs::path out = dir_ / "run";
  const CliRun r = Epinet("learn --model " + Model("tendon_pointmass") + " --quiet --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream res(out / "result.json");
  const json j = json::parse(res);
  EXPECT_EQ(j["status"], "converged");
  EXPECT_TRUE(j["task_success"].get<bool>());
  EXPECT_EQ(j["operating_point"]["qpos"].size(), 2u);
  EXPECT_EQ(j["operating_point"]["qvel"].size(), 2u);
  EXPECT_EQ(j["operating_point"]["ctrl"].size(), 2u);
  EXPECT_LE(j["operating_point"]["qacc_residual"].get<double>(), 1e-9);
  EXPECT_EQ(j["limits"]["ctrl_clamped_steps"], 0);
  EXPECT_EQ(j["limits"]["joint_limit_steps"], 0);
  std::ifstream csv(out / "iterations.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_NE(header.find(",ctrl_clamped,joint_limit"), std::string::npos);
  std::ifstream cfg(out / "config.json");
  EXPECT_EQ(json::parse(cfg)["plant"], "mjcf");
}

// Bad input: exit 2, one line naming the problem, nothing written.
TEST_F(MjcfCli, BadModelsExitTwoWithOneLineAndWriteNothing) {
  const struct {
    std::string args, needle;
  } cases[] = {
      {"--model " + Model("ball_joint"), "not a slide or hinge joint"},
      {"--model " + Model("resting_ball"), "has 1 contact(s), e.g. geoms floor / ball"},
      {"--model " + Model("no_actuator"), "no actuators"},
      {"--model " + Model("filter_actuator"), "actuator \"lagged\" has an activation state (dyntype filter)"},
      {"--model " + Model("filter_actuator") + " --actuators direct", "actuator \"lagged\" has an activation state"},
      {"--model " + Model("lift") + " --keyframe nope", "no keyframe named \"nope\""},
      {"--model " + Model("lift") + " --actuators twist", "no equilibrium near the operating pose (qpos0): joint \"lift\""},
      {"--plant mjcf", "needs a model"},
  };
  for (const auto& c : cases) {
    const fs::path out = dir_ / "out";
    const CliRun r = Epinet("learn " + c.args + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  const CliRun l =
      Epinet("linearize --model " + Model("lift") + " --actuators twist --out " + (dir_ / "lin.json").string());
  EXPECT_EQ(l.status, 2) << l.err;
  EXPECT_FALSE(fs::exists(dir_ / "lin.json"));
}

}  // namespace
}  // namespace epinet
