// Claims about a whole learner run that a wrong constant or a dropped line would break while the
// run still "converges": the presets' cost, readout and optimum against an independent
// computation, the stop rule at its exact boundary, every config key reaching the learner, and
// sample reuse after a lesion at a later episode (docs/method.md §2–§5, docs/beyond_the_paper.md).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "epinet/jobs/learn_job.h"
#include "epinet/known_model/lqr.h"
#include "epinet/plants/problem.h"
#include "epinet/plants/resolve.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"
#include "support/compare.h"

namespace epinet {
namespace {

using testing::CompareMatrices;
using testing::RelFro;

// A CSV of numbers written with 17 significant digits (tests/data/golden/make_golden.py).
Eigen::MatrixXd ReadCsv(const std::string& name) {
  const std::string path = std::string(EPINET_SOURCE_DIR) + "/tests/data/golden/" + name;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  Eigen::MatrixXd M(rows.size(), rows.empty() ? 0 : rows[0].size());
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].size() != static_cast<size_t>(M.cols())) throw std::runtime_error("ragged " + path);
    for (size_t k = 0; k < rows[i].size(); ++k) M(i, k) = rows[i][k];
  }
  return M;
}

Settings Preset(std::string plant, std::uint64_t seed = 1) {
  Config c;
  c.Set("plant", plant);
  c.Set("seed", seed);
  return Resolve(c);
}

// The presets at seed 1 against tests/data/golden/, computed in NumPy/SciPy from the paper's
// equations: Q = blkdiag(10 I, 0, 2 I) / diag(1, 10, 1, 10, 2 I), R = 2 I, the seed's readout b,
// and W* of the discounted DARE. The learner must reach that W*, not the optimum of whatever
// cost the code happens to build.
TEST(GoldenProblem, PresetsMatchAnIndependentComputation) {
  for (std::string plant : {"pointmass", "cartpole"}) {
    const std::string name = plant;
    SCOPED_TRACE(name);
    const Settings s = Preset(plant);
    Rng rng(s.seed);
    const Problem pr = BuildProblem(s, rng);
    EXPECT_TRUE(CompareMatrices(pr.cost.Q, ReadCsv(name + "_seed1_Q.csv"), 0));
    EXPECT_TRUE(CompareMatrices(pr.cost.R, ReadCsv(name + "_seed1_R.csv"), 0));
    EXPECT_TRUE(CompareMatrices(pr.b, ReadCsv(name + "_seed1_b.csv"), 0));
    const Eigen::MatrixXd W_golden = ReadCsv(name + "_seed1_Wstar.csv");
    const AugmentedSystem sys = pr.PaperSystem();
    EXPECT_LE(RelFro(DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, s.gamma).W, W_golden), 1e-10);

    const LearnReport rep = RunLearn(s);
    ASSERT_EQ(rep.learn.status, LearnStatus::kConverged) << rep.learn.message;
    EXPECT_LE(RelFro(rep.W_star, W_golden), 1e-10);
    EXPECT_LE(RelFro(rep.learn.W, W_golden), 1e-8);
    EXPECT_TRUE(rep.task.success);
  }
}

// ‖H_k − H_{k−1}‖_F ≤ tol ‖H_k‖_F: a tolerance equal to a recorded dH_rel stops at that
// episode; the next double below it does not.
TEST(StopRule, StopsExactlyAtTheBoundary) {
  for (std::string plant : {"pointmass", "cartpole"}) {
    SCOPED_TRACE(plant);
    Config c;
    c.Set("plant", plant);
    c.Set("seed", 4);
    c.Set("tol", 1e-300);  // never met in 6 episodes
    c.Set("max_iter", 6);
    const LearnReport full = RunLearn(Resolve(c));
    ASSERT_EQ(full.learn.history.size(), 6u) << full.learn.message;
    std::vector<double> dH;
    for (const IterationRecord& r : full.learn.history) dH.push_back(r.dH_rel);
    ASSERT_TRUE(std::isnan(dH[0]));
    // Episodes at which dH_rel is a new minimum: a tolerance equal to it stops there first.
    double best = std::numeric_limits<double>::infinity();
    int checked = 0;
    for (int j = 1; j < 5; ++j) {  // the 6th episode is max_iter: nothing to see below it
      if (!(dH[j] < best)) continue;
      best = dH[j];
      c.Set("tol", dH[j]);
      const LearnReport at = RunLearn(Resolve(c));
      EXPECT_EQ(at.learn.status, LearnStatus::kConverged);
      EXPECT_EQ(at.learn.iterations, j + 1) << "tol = dH_rel of episode " << j;
      c.Set("tol", std::nextafter(dH[j], 0.0));
      const LearnReport below = RunLearn(Resolve(c));
      EXPECT_GT(below.learn.iterations, j + 1) << "tol just below dH_rel of episode " << j;
      ++checked;
    }
    EXPECT_GE(checked, 2);
  }
}

// The same rule ends a discount-annealing stage (docs/method.md §5): a tolerance equal to a
// stage's recorded dH_rel raises γ right after that iteration; the next double below it keeps
// the stage going.
TEST(StopRule, AnnealingStageEndsExactlyAtTheBoundary) {
  int raised = 0;
  for (std::string plant : {"pointmass", "cartpole"}) {
    SCOPED_TRACE(plant);
    Config c;
    c.Set("plant", plant);
    c.Set("seed", 4);
    c.Set("W0", ToString(InitialPolicy::kZero));
    c.Set("strategy", ToString(Strategy::kAnneal));
    c.Set("recover", false);
    c.Set("tol", 1e-300);  // no stage ends in 6 iterations
    c.Set("max_iter", 6);
    const LearnReport first = RunLearn(Resolve(c));
    const auto& h = first.learn.history;
    ASSERT_EQ(h.size(), 6u) << first.learn.message;
    for (const IterationRecord& r : h) ASSERT_EQ(r.gamma, h[0].gamma) << "one stage only";
    double best = std::numeric_limits<double>::infinity();
    int checked = 0;
    for (int j = 1; j < 5; ++j) {
      if (!(h[j].dH_rel < best)) continue;
      best = h[j].dH_rel;
      c.Set("tol", h[j].dH_rel);
      const LearnReport at = RunLearn(Resolve(c));
      if (h[j].gamma < at.problem.settings.gamma) {  // a discount stage: γ is raised next
        ASSERT_GT(at.learn.history.size(), static_cast<size_t>(j + 1)) << at.learn.message;
        EXPECT_GT(at.learn.history[j + 1].gamma, h[j].gamma) << "tol = dH_rel of iteration " << j;
        ++raised;
      } else {  // already at the target γ (W0 = 0 admissible there): the run ends
        EXPECT_EQ(at.learn.status, LearnStatus::kConverged) << at.learn.message;
        EXPECT_EQ(at.learn.iterations, j + 1) << "tol = dH_rel of iteration " << j;
      }
      c.Set("tol", std::nextafter(h[j].dH_rel, 0.0));
      const LearnReport below = RunLearn(Resolve(c));
      ASSERT_GT(below.learn.history.size(), static_cast<size_t>(j + 1)) << below.learn.message;
      EXPECT_EQ(below.learn.history[j + 1].gamma, h[j].gamma) << "tol just below dH_rel of iteration " << j;
      ++checked;
    }
    EXPECT_GE(checked, 2);
  }
  EXPECT_GE(raised, 2) << "no discount stage was ended by the rule";
}

// Every key the learner reads, set away from its default in a JSON config, reaches the
// learner's settings; and the ones with an observable effect show it in the run.
TEST(LearnerSettings, EveryConfigKeyReachesTheLearner) {
  const PolicyIterationSettings d;
  const Settings s = Resolve(ConfigFromJson(json::parse(R"({
      "plant": "pointmass", "gamma": 0.95, "sigma2": 0.02, "T": 450, "tol": 3e-7,
      "max_iter": 17, "divergence_bound": 1e6, "solver": "colpiv_qr",
      "lesion": {"units": [2, 5], "at": 3}})")));
  const PolicyIterationSettings& ps = s.learner();
  EXPECT_EQ(ps.gamma, 0.95);
  EXPECT_EQ(ps.sigma2, 0.02);
  EXPECT_EQ(ps.T, 450);
  EXPECT_EQ(ps.tol, 3e-7);
  EXPECT_EQ(ps.max_iter, 17);
  EXPECT_EQ(ps.divergence_bound, 1e6);
  EXPECT_EQ(ps.solver, LstsqSolver::kColPivQR);
  ASSERT_TRUE(ps.lesion.has_value());
  EXPECT_EQ(ps.lesion->units, (std::vector<int>{2, 5}));
  EXPECT_EQ(ps.lesion->at_episode, 3);
  EXPECT_FALSE(ps.lesion->after_convergence);
  // None of these is the learner's own default, so the test sees a lost assignment.
  EXPECT_NE(ps.gamma, d.gamma);
  EXPECT_NE(ps.sigma2, d.sigma2);
  EXPECT_NE(ps.T, d.T);
  EXPECT_NE(ps.tol, d.tol);
  EXPECT_NE(ps.max_iter, d.max_iter);
  EXPECT_NE(ps.divergence_bound, d.divergence_bound);
  EXPECT_NE(ps.solver, d.solver);

  const LearnReport rep = RunLearn(s);
  ASSERT_EQ(rep.learn.status, LearnStatus::kConverged) << rep.learn.message;
  EXPECT_EQ(rep.learn.lesion_episode, 3);
  for (const IterationRecord& r : rep.learn.history) {
    EXPECT_EQ(r.gamma, 0.95);
    EXPECT_EQ(r.samples, 450);
    EXPECT_EQ(r.lesioned, r.k >= 3);
  }
  // W* is the γ = 0.95 optimum of the lesioned plant.
  const AugmentedSystem sys = rep.problem.PaperSystem({2, 5});
  EXPECT_TRUE(CompareMatrices(rep.W_star, DiscountedDare(sys.A, sys.B, rep.problem.cost.Q, rep.problem.cost.R, 0.95).W, 0));
  EXPECT_LE(rep.W_rel_err, 1e-6);

  // No exploration from W0 = 0: u ≡ 0, the u-features vanish, the regression is rank deficient
  // although T ≥ p.
  Config quiet;
  quiet.Set("sigma2", 0.0);
  const Settings sq = Resolve(quiet);
  ASSERT_GE(sq.T, sq.feature_count());
  const LearnReport r0 = RunLearn(sq);
  EXPECT_EQ(r0.learn.status, LearnStatus::kRankDeficient) << r0.learn.message;
  ASSERT_EQ(r0.learn.history.size(), 1u);
  EXPECT_LT(r0.learn.history[0].rank, sq.feature_count());

  // A divergence bound below the cart-pole's first excursion from W0 = 0 ends the run at once.
  Config wild;
  wild.Set("plant", "cartpole");
  wild.Set("W0", ToString(InitialPolicy::kZero));
  wild.Set("divergence_bound", 1e8);
  const LearnReport far = RunLearn(Resolve(wild));
  wild.Set("divergence_bound", 2.0);
  const LearnReport near = RunLearn(Resolve(wild));
  EXPECT_EQ(near.learn.status, LearnStatus::kDiverged);
  EXPECT_NE(far.learn.message, near.learn.message);
}

// Sample reuse with a lesion from episode k > 0: the stored transitions of the intact plant must
// be dropped, and the run converges to the lesioned plant's optimum.
TEST(Reuse, LesionAtALaterEpisodeLearnsTheLesionedOptimum) {
  for (int at : {1, 3}) {
    SCOPED_TRACE("lesion at " + std::to_string(at));
    Config c;
    c.Set("plant", "pointmass");
    c.Set("seed", 2);
    c.Set("strategy", ToString(Strategy::kReuse));
    c.Set("lesion", LesionJson(LesionSchedule{{0, 4, 7}, at, false}));
    const LearnReport rep = RunLearn(Resolve(c));
    ASSERT_EQ(rep.learn.status, LearnStatus::kConverged) << rep.learn.message;
    EXPECT_EQ(rep.learn.lesion_episode, at);
    const AugmentedSystem sys = rep.problem.PaperSystem({0, 4, 7});
    const Eigen::MatrixXd W_lesioned =
        DiscountedDare(sys.A, sys.B, rep.problem.cost.Q, rep.problem.cost.R, c.values.gamma).W;
    EXPECT_LE(RelFro(rep.learn.W, W_lesioned), 1e-8);
    EXPECT_TRUE(rep.task.success);
    // The last H is the lesioned plant's Q-function of the last W, not a blend with intact data.
    EXPECT_LT(rep.metrics.back().H_eval_err, 1e-8);
  }
}

// The same after convergence: the intact plant's transitions are dropped when the lesion comes.
TEST(Reuse, LesionAfterConvergenceLearnsTheLesionedOptimum) {
  Config c;
  c.Set("plant", "pointmass");
  c.Set("seed", 2);
  c.Set("strategy", ToString(Strategy::kReuse));
  c.Set("lesion", LesionJson(LesionSchedule{{0, 4, 7}, 0, true}));
  const LearnReport rep = RunLearn(Resolve(c));
  ASSERT_EQ(rep.learn.status, LearnStatus::kConverged) << rep.learn.message;
  ASSERT_GT(rep.learn.lesion_episode, 0);
  const AugmentedSystem sys = rep.problem.PaperSystem({0, 4, 7});
  const Eigen::MatrixXd W_lesioned = DiscountedDare(sys.A, sys.B, rep.problem.cost.Q, rep.problem.cost.R, c.values.gamma).W;
  EXPECT_LE(RelFro(rep.learn.W, W_lesioned), 1e-8);
  EXPECT_TRUE(rep.task.success);
  // Every H after the lesion is the lesioned plant's Q-function of its W, not a blend.
  for (size_t i = 0; i < rep.learn.history.size(); ++i)
    if (rep.learn.history[i].k > rep.learn.lesion_episode) {
      EXPECT_LT(rep.metrics[i].H_eval_err, 1e-8) << "k = " << i;
    }
}

}  // namespace
}  // namespace epinet
