// Claims about what `learn` writes (README "The command line"): every column of iterations.csv
// holds the quantity its header names, for every iteration, and result.json's W_star is the
// reference model's optimum (MuJoCo's own linearisation on that backend), not the paper model's.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "epinet/core/io.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/plants/resolve.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

class LearnOutputs : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "epinet-outputs-test-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  return cells;
}

// Rows of iterations.csv as column name → cell.
std::vector<std::map<std::string, std::string>> ReadCsv(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = Split(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = Split(line);
    EXPECT_EQ(cells.size(), header.size()) << line;
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

Eigen::MatrixXd ReadMatrix(const fs::path& path, const char* key) {
  std::ifstream in(path);
  return MatrixFromJson(nlohmann::json::parse(in).at(key));
}

TEST_F(LearnOutputs, EveryCsvColumnHoldsItsQuantity) {
  Config c;
  c.Set("plant", "pointmass");
  c.Set("lesion", LesionJson(LesionSchedule{{1, 6}, 2, false}));
  const LearnReport rep = RunLearn(Resolve(c));
  ASSERT_EQ(rep.learn.status, LearnStatus::kConverged) << rep.learn.message;
  WriteLearnOutputs(dir_.string(), rep);
  const auto rows = ReadCsv(dir_ / "iterations.csv");
  ASSERT_EQ(rows.size(), rep.learn.history.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    SCOPED_TRACE("row " + std::to_string(i));
    const IterationRecord& r = rep.learn.history[i];
    const IterationMetrics& m = rep.metrics[i];
    EXPECT_EQ(rows[i].at("k"), std::to_string(r.k));
    EXPECT_EQ(rows[i].at("gamma"), CsvNumber(r.gamma));
    EXPECT_EQ(rows[i].at("samples"), std::to_string(r.samples));
    EXPECT_EQ(rows[i].at("W_rel_err"), CsvNumber(m.W_rel_err));
    EXPECT_EQ(rows[i].at("dH_rel"), CsvNumber(r.dH_rel));
    EXPECT_EQ(rows[i].at("H_eval_err"), CsvNumber(m.H_eval_err));
    EXPECT_EQ(rows[i].at("J_ratio"), CsvNumber(m.J_ratio));
    EXPECT_EQ(rows[i].at("episode_cost"), CsvNumber(r.episode_cost));
    EXPECT_EQ(rows[i].at("lesioned"), r.k >= 2 ? "1" : "0");
    EXPECT_EQ(rows[i].at("rank"), std::to_string(r.rank));
    EXPECT_EQ(rows[i].at("cond_estimate"), CsvNumber(r.cond_estimate));
  }
  // The first iteration has no previous H; later ones a finite change, and the Q-function
  // error of an exact-data fit is tiny while dH_rel is not.
  EXPECT_EQ(rows[0].at("dH_rel"), "nan");
  EXPECT_LT(std::stod(rows[1].at("H_eval_err")), 1e-6);
  EXPECT_GT(std::stod(rows[1].at("dH_rel")), 1e-3);
  const Eigen::MatrixXd W = ReadMatrix(dir_ / "result.json", "W");
  EXPECT_EQ(W, rep.learn.W);
  EXPECT_EQ(ReadMatrix(dir_ / "result.json", "W_star"), rep.W_star);
  EXPECT_EQ(ReadMatrix(dir_ / "result.json", "W_star_intact"), rep.W_star_intact);
  // H is the Q-function whose greedy step gave W: the last iteration's, for a converged run.
  EXPECT_EQ(ReadMatrix(dir_ / "result.json", "H"), rep.learn.history.back().H);
}

// FinalQFunction: the last record whose W_{k+1} is the final W; none when no record's is.
TEST(FinalQFunction, IsTheLastRecordWhoseGreedyStepGaveW) {
  LearnResult r;
  r.W = Eigen::MatrixXd::Constant(1, 2, 3.0);
  EXPECT_FALSE(FinalQFunction(r).has_value());
  IterationRecord a, b, c;
  a.H = Eigen::MatrixXd::Constant(3, 3, 1.0);
  a.W_next = r.W;
  b.H = Eigen::MatrixXd::Constant(3, 3, 2.0);
  b.W_next = r.W;
  c.H = Eigen::MatrixXd::Constant(3, 3, 4.0);
  c.W_next = Eigen::MatrixXd::Constant(1, 2, 5.0);  // a later record that did not give W (a failed one)
  r.history = {a, b, c};
  ASSERT_TRUE(FinalQFunction(r).has_value());
  EXPECT_EQ(*FinalQFunction(r), b.H);
  r.history = {c};
  EXPECT_FALSE(FinalQFunction(r).has_value());
}

// The per-iteration curve is that of the improved policy W_{k+1}: it ends at the reported error
// of the final W, and its first point is not the error of W0.
// Why a finished run did not succeed (the command line's exit status 3): its status unless
// converged, its task check unless passed, both when both.
TEST(LearnFailure, NamesTheStatusAndTheTask) {
  LearnReport rep;
  rep.learn.status = LearnStatus::kConverged;
  rep.learn.iterations = 7;
  rep.task.success = true;
  EXPECT_EQ(LearnFailure(rep), "");
  rep.task.success = false;
  EXPECT_EQ(LearnFailure(rep), "task failed");
  rep.learn.status = LearnStatus::kMaxIter;
  EXPECT_EQ(LearnFailure(rep), "status max_iter after 7 episodes; task failed");
  rep.task.success = true;
  EXPECT_EQ(LearnFailure(rep), "status max_iter after 7 episodes");
}

TEST(LearnMetrics, CurveEndsAtTheReportedError) {
  Config c;
  c.Set("plant", "cartpole");
  const LearnReport rep = RunLearn(Resolve(c));
  ASSERT_EQ(rep.learn.status, LearnStatus::kConverged) << rep.learn.message;
  ASSERT_GE(rep.metrics.size(), 2u);
  EXPECT_NEAR(rep.metrics.back().W_rel_err, rep.W_rel_err, 1e-12);
  const double W0_err = (rep.problem.W0 - rep.W_star).norm() / rep.W_star.norm();
  EXPECT_GT(std::abs(rep.metrics.front().W_rel_err - W0_err), 1e-3);
}

// The stop rule's quantity as docs/method.md §2 defines it, ‖H_k − H_{k−1}‖_F / ‖H_k‖_F, in the
// records of every strategy.
TEST(LearnMetrics, DHRelIsRelativeToTheNewH) {
  for (Strategy kind : {Strategy::kPaper, Strategy::kReuse}) {
    Config c;
    c.Set("strategy", ToString(kind));
    const LearnReport rep = RunLearn(Resolve(c));
    ASSERT_EQ(rep.learn.status, LearnStatus::kConverged) << rep.learn.message;
    const auto& h = rep.learn.history;
    ASSERT_GE(h.size(), 3u);
    for (size_t k = 1; k < h.size(); ++k) {
      if (!h[k].H.size() || !h[k - 1].H.size()) continue;
      const double expected = (h[k].H - h[k - 1].H).norm() / h[k].H.norm();
      EXPECT_NEAR(h[k].dH_rel, expected, 1e-12 * expected) << ToString(kind) << " k = " << k;
    }
  }
}

// Sample reuse stops exactly at the boundary dH_rel = tol: with tol set to the last iteration's
// dH_rel the run is the same and stops at the same iteration.
TEST(LearnMetrics, ReuseStopsExactlyAtTheBoundary) {
  Config c;
  c.Set("strategy", ToString(Strategy::kReuse));
  const LearnReport first = RunLearn(Resolve(c));
  ASSERT_EQ(first.learn.status, LearnStatus::kConverged) << first.learn.message;
  c.Set("tol", first.learn.history.back().dH_rel);
  ASSERT_LT(c.values.tol, 1e-6);
  const LearnReport again = RunLearn(Resolve(c));
  EXPECT_EQ(again.learn.status, LearnStatus::kConverged) << again.learn.message;
  EXPECT_EQ(again.learn.iterations, first.learn.iterations);
  EXPECT_EQ(again.learn.W, first.learn.W);
}

TEST_F(LearnOutputs, MujocoResultNamesTheReferenceOptimum) {
  json j;
  j["plant"] = "pointmass";
  j["backend"] = "mujoco";
  j["max_iter"] = 3;  // W_star does not depend on how far the learner got
  const LearnReport rep = RunLearn(Resolve(ConfigFromJson(j)));
  ASSERT_EQ(rep.problem.reference_name, "mujoco_discrete");
  WriteLearnOutputs(dir_.string(), rep);
  const Eigen::MatrixXd W_star = ReadMatrix(dir_ / "result.json", "W_star");
  const Eigen::MatrixXd W_star_paper = ReadMatrix(dir_ / "result.json", "W_star_paper");
  EXPECT_EQ(W_star, rep.W_star);
  EXPECT_EQ(W_star_paper, rep.W_star_paper);
  EXPECT_GT((W_star - W_star_paper).norm(), 1e-4 * W_star.norm());
}

}  // namespace
}  // namespace epinet
