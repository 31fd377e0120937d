// Algorithm 1 driving MuJoCo (docs/method.md §6): the point mass (linear on MuJoCo too) converges
// to the optimum of MuJoCo's own discrete linearisation; the cart-pole trained on a small range
// lands close to its W* and balances; the MuJoCo-specific facts of docs/method.md §6 hold.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>
#include <string>

#include "epinet/plants/resolve.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/known_model/lqr.h"
#include "epinet/backends/mujoco_backend.h"
#include "epinet/plants/cartpole.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"
#include "support/mujoco_fixture.h"
#include "support/process.h"

#include "support/settings.h"

namespace epinet {
using testing::Resolved;
namespace {

using mjtest::MujocoTest;

Config MujocoSettings(const std::string& plant, const json& extra = json::object()) {
  json j = extra;
  j["plant"] = plant;
  j["backend"] = "mujoco";
  Config s = ConfigFromJson(j);
  return s;
}

double RelFro(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / b.norm(); }

class MujocoLearn : public MujocoTest {};

TEST_F(MujocoLearn, PointMassConvergesToMujocosOptimum) {
  const Settings s = Resolved(MujocoSettings("pointmass"));
  EXPECT_EQ(s.tol, 1e-6);
  const LearnReport r = RunLearn(Resolved(s));
  EXPECT_EQ(r.learn.status, LearnStatus::kConverged) << r.learn.message;
  EXPECT_EQ(r.problem.reference_name, "mujoco_discrete");
  EXPECT_LE(r.W_rel_err, 1e-6);  // acceptance bound; measured 2e-13
  EXPECT_TRUE(r.task.success);
  // MuJoCo's map of the point mass is close to, but not, the paper's Euler map.
  EXPECT_GT(r.W_rel_err_paper, 1e-4);
}

TEST_F(MujocoLearn, CartPoleTrainedOnTwoDegreesBalances) {
  const Settings s = Resolved(MujocoSettings("cartpole", {{"theta0_max", 2}}));
  EXPECT_EQ(s.W0, InitialPolicy::kPaper);
  EXPECT_EQ(s.tol, kMujocoTol);
  const LearnReport r = RunLearn(Resolved(s));
  EXPECT_EQ(r.learn.status, LearnStatus::kConverged) << r.learn.message;
  EXPECT_LE(r.W_rel_err, 1e-2);  // measured 2.4e-3 (seed 1)
  EXPECT_LT(r.J_ratio, 1.001);
  EXPECT_TRUE(r.task.success) << "max |theta| " << r.task.max_abs_theta_deg;
}

// Beyond the paper on MuJoCo: the cart-pole from W0 = 0 by discount annealing, with the
// small-signal defaults that keep the rollouts of unstable policies in the linear regime.
TEST_F(MujocoLearn, CartPoleFromZeroByAnnealing) {
  const Settings s = Resolved(MujocoSettings("cartpole", {{"W0", "zero"}, {"strategy", "anneal"}, {"seed", 2}}));
  EXPECT_EQ(s.theta0_max_deg, kMujocoSmallSignalTheta0Deg);
  EXPECT_EQ(s.sigma2, kMujocoSmallSignalSigma2);
  const LearnReport r = RunLearn(Resolved(s));
  EXPECT_EQ(r.learn.status, LearnStatus::kConverged) << r.learn.message;
  EXPECT_LE(r.W_rel_err, 1e-6);  // against MuJoCo's own W*; measured 3.3e-8 (seeds 1-6: 1e-8 ... 8e-8)
  EXPECT_TRUE(r.task.success) << "max |theta| " << r.task.max_abs_theta_deg;
  // A config that names theta0_max or sigma2 keeps them.
  const Settings g = Resolved(MujocoSettings("cartpole", {{"strategy", "anneal"}, {"theta0_max", 3}, {"sigma2", 0.02}}));
  EXPECT_EQ(g.theta0_max_deg, 3.0);
  EXPECT_EQ(g.sigma2, 0.02);
}

TEST_F(MujocoLearn, SpecFactsOfTheSampledNonlinearPlant) {
  // docs/method.md §6: MuJoCo's discrete linearisation has unstable eigenvalue ≈ 1.7446; its
  // optimum is ~13 % from the paper's W*; the Euler-designed nominal W0 does not stabilise it, the
  // paper's own W* does (ρ ≈ 0.94).
  const Settings s = Resolved(MujocoSettings("cartpole"));
  const MujocoBackend backend(Resolved(s));
  Rng rng(s.seed);
  Problem pr = BuildProblem(Resolved(s), rng);
  backend.Prepare(pr);
  EXPECT_NEAR(SpectralRadius(pr.reference.Ad), 1.7446, 2e-3);
  EXPECT_NEAR(SpectralRadius(pr.paper.Ad), 1.5565, 5e-5);
  const AugmentedSystem ref = pr.ReferenceSystem(), paper = pr.PaperSystem();
  const Eigen::MatrixXd W_ref = DiscountedDare(ref.A, ref.B, pr.cost.Q, pr.cost.R, s.gamma).W;
  const Eigen::MatrixXd W_paper = DiscountedDare(paper.A, paper.B, pr.cost.Q, pr.cost.R, s.gamma).W;
  EXPECT_NEAR(RelFro(W_paper, W_ref), 0.13, 0.03);
  EXPECT_TRUE(pr.W0.isApprox(W_paper, 1e-12)) << "default W0 on MuJoCo is the paper's W*";
  EXPECT_NEAR(SpectralRadius(ref.A + ref.B * W_paper), 0.94, 0.02);
  const Eigen::MatrixXd W_nominal = NominalCartPoleW0(pr.settings, pr.b);
  EXPECT_GT(SpectralRadius(ref.A + ref.B * W_nominal), 1.0);
}

TEST_F(MujocoLearn, FallAngleEndsTheRun) {
  const Settings s = Resolved(MujocoSettings("cartpole", {{"fall_angle", 3}, {"W0", "zero"}}));
  const LearnReport r = RunLearn(Resolved(s));
  EXPECT_EQ(r.learn.status, LearnStatus::kFell) << r.learn.message;
  EXPECT_EQ(r.learn.iterations, 1);
}

TEST_F(MujocoLearn, LinearBackendIsUnchangedThroughMakeBackend) {
  Config s;
  s.Set("plant", "pointmass");
  const LearnReport a = RunLearn(Resolved(s)), b = RunLearn(Resolved(s));
  EXPECT_EQ(a.learn.W, b.learn.W);
  EXPECT_EQ(a.problem.reference_name, "paper_euler");
  EXPECT_TRUE(a.problem.backend_info.is_null());
}

TEST(MujocoLearnInput, BadModelsAreConfigErrors) {
  EXPECT_THROW(MujocoBackend(Resolved(MujocoSettings("cartpole", {{"model", "/nonexistent/model.xml"}}))), ConfigError);
  const std::string cart = std::string(EPINET_SOURCE_DIR) + "/models/cartpole.xml";
  EXPECT_THROW(MujocoBackend(Resolved(MujocoSettings("pointmass", {{"model", cart}}))), ConfigError);  // 1 actuator, needs 2
  EXPECT_THROW(MujocoBackend(Resolved(MujocoSettings("cartpole", {{"joints", {"slider", "elbow"}}}))), ConfigError);
  EXPECT_THROW(MujocoBackend(Resolved(MujocoSettings("cartpole", {{"dt", 0.1003}}))), ConfigError);
  EXPECT_THROW(Resolved(MujocoSettings("cartpole", {{"fall_angle", 0}})), ConfigError);
}

TEST(MujocoLearnCli, BadModelExitsTwoWithOneLineAndNoOutput) {
  namespace fs = std::filesystem;
  const fs::path out = fs::temp_directory_path() / ("epinet_mujoco_cli_" + std::to_string(::getpid()));
  const testing_support::Completed r =
      testing_support::Run({EPINET_BINARY, "learn", "--plant", "cartpole", "--backend", "mujoco", "--model",
                            std::string(EPINET_SOURCE_DIR) + "/tests/data/invalid.xml", "--out", out.string()});
  EXPECT_EQ(r.status, 2);
  EXPECT_FALSE(fs::exists(out)) << "nothing may be written";
  std::istringstream in(r.err);
  std::string line, rest;
  std::getline(in, line);
  EXPECT_NE(line.find("telescope"), std::string::npos) << line;  // MuJoCo's own message
  EXPECT_FALSE(std::getline(in, rest)) << "one line only";
}

}  // namespace
}  // namespace epinet
