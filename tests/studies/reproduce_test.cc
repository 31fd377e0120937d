// `epinet reproduce` on a tiny grid: table columns, a few known facts, and jobs-independence.
#include <algorithm>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "epinet/core/error.h"
#include "epinet/plants/resolve.h"
#include "epinet/studies/reproduce.h"
#include "support/temp_dir.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

std::vector<std::map<std::string, std::string>> ReadCsv(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) cols.push_back(c);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::map<std::string, std::string> r;
    size_t i = 0;
    for (std::string c; std::getline(ls, c, ',');) r[cols.at(i++)] = c;
    EXPECT_EQ(i, cols.size()) << line;
    rows.push_back(r);
  }
  return rows;
}

using test::Slurp;

class Reproduce : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("epinet_reproduce_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  ReproduceOptions Options(const std::string& sub, std::vector<std::string> only, int jobs) {
    ReproduceOptions o;
    o.out = (dir_ / sub).string();
    o.quick = true;
    o.only = std::move(only);
    o.jobs = jobs;
    o.backends = {BackendKind::kLinear};
    o.progress = false;
    return o;
  }
  fs::path dir_;
};

TEST_F(Reproduce, ThresholdAndLesionFacts) {
  RunReproduce(Options("a", {"threshold", "robustness"}, 2));
  const auto thr = ReadCsv(dir_ / "a/threshold.csv");
  ASSERT_FALSE(thr.empty());
  for (const auto& r : thr) {
    if (r.at("T_minus_p") == "-1") {
      EXPECT_EQ(r.at("status"), "rank_deficient") << r.at("n");
    }
    if (r.at("T_minus_p") == "0") {
      EXPECT_EQ(r.at("status"), "converged") << r.at("n");
    }
  }
  const auto rob = ReadCsv(dir_ / "a/robustness.csv");
  int pm80 = 0, pm80_ok = 0;
  for (const auto& r : rob) {
    ASSERT_TRUE(r.count("dare_task_success"));
    if (r.at("plant") == "pointmass" && r.at("percent") == "80") {
      ++pm80;
      pm80_ok += r.at("task_success") == "1";
    }
  }
  EXPECT_GT(pm80, 0);
  EXPECT_EQ(pm80_ok, pm80);  // the paper's claim: the point mass still succeeds with 80 % lesioned
}

TEST_F(Reproduce, ResultsDoNotDependOnJobsOrSharding) {
  RunReproduce(Options("j1", {"threshold"}, 1));
  RunReproduce(Options("j2", {"threshold"}, 2));
  EXPECT_EQ(Slurp(dir_ / "j1/threshold.csv"), Slurp(dir_ / "j2/threshold.csv"));
  ReproduceOptions s1 = Options("s1", {"threshold"}, 1), s2 = Options("s2", {"threshold"}, 1);
  s1.shard_index = 0;
  s1.shard_count = 2;
  s2.shard_index = 1;
  s2.shard_count = 2;
  RunReproduce(s1);
  RunReproduce(s2);
  MergeShards({s1.out, s2.out}, (dir_ / "merged").string());
  EXPECT_EQ(Slurp(dir_ / "j1/threshold.csv"), Slurp(dir_ / "merged/threshold.csv"));

  // One shard of two: refused, unless asked for, and then marked partial in the manifest.
  EXPECT_THROW(MergeShards({s1.out}, (dir_ / "partial").string()), ConfigError);
  EXPECT_FALSE(fs::exists(dir_ / "partial"));
  MergeShards({s1.out}, (dir_ / "partial").string(), /*allow_partial=*/true);
  const nlohmann::json m = nlohmann::json::parse(Slurp(dir_ / "partial/manifest.json"));
  EXPECT_EQ(m["partial"], true);
  EXPECT_EQ(m["missing_shards"], nlohmann::json::array({2}));
  EXPECT_EQ(nlohmann::json::parse(Slurp(dir_ / "merged/manifest.json"))["partial"], false);
  {
    // The merged manifest hashes the merged CSVs (those of the unsharded run) and names no journal.
    const nlohmann::json mm = nlohmann::json::parse(Slurp(dir_ / "merged/manifest.json"));
    const nlohmann::json mj = nlohmann::json::parse(Slurp(dir_ / "j1/manifest.json"));
    EXPECT_EQ(mm["files"], mj["files"]);
    EXPECT_FALSE(mm.contains("journal"));
    EXPECT_EQ(mj["files"]["threshold.csv"], ContentHash(Slurp(dir_ / "j1/threshold.csv")));
  }
  // A shard whose rows do not match its manifest is refused, naming the file.
  std::ofstream(fs::path(s2.out) / "threshold.csv", std::ios::app) << "1,pointmass,2,36,36,0,converged,0\n";
  try {
    MergeShards({s1.out, s2.out}, (dir_ / "bad").string());
    ADD_FAILURE() << "merged a shard with an extra row";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("threshold.csv"), std::string::npos) << e.what();
  }
}

// On MuJoCo: the point mass (linear dynamics) still converges to its W*; the gap study's basins
// show the linear theory holding to 60° on the linear model but only ~15° on the real pendulum
// (docs/method.md §6); and the CSVs do not depend on --jobs with MuJoCo in the threads.
TEST_F(Reproduce, MujocoFactsAndJobsIndependence) {
  ReproduceOptions a = Options("m2", {"convergence", "gap"}, 2), b = Options("m1", {"convergence", "gap"}, 1);
  a.backends = b.backends = {BackendKind::kMujoco};
  RunReproduce(a);
  RunReproduce(b);
  for (const char* table : {"convergence.csv", "gap.csv", "gap_openloop.csv", "gap_training.csv"})
    EXPECT_EQ(Slurp(dir_ / "m1" / table), Slurp(dir_ / "m2" / table)) << table;

  std::map<std::string, double> final_err;  // seed → last W_rel_err of the point mass
  for (const auto& r : ReadCsv(dir_ / "m2/convergence.csv"))
    if (r.at("plant") == "pointmass") final_err[r.at("seed")] = std::stod(r.at("W_rel_err"));
  ASSERT_EQ(final_err.size(), 2u);
  for (const auto& [seed, err] : final_err) EXPECT_LE(err, 1e-8) << "seed " << seed;

  // Basin of W* of MuJoCo's linearisation: largest θ0 up to which every start balances.
  std::map<std::string, std::vector<std::pair<double, bool>>> pts;
  for (const auto& r : ReadCsv(dir_ / "m2/gap.csv"))
    if (r.at("controller") == "W_star_mujoco")
      pts[r.at("plant")].push_back({std::stod(r.at("theta0_deg")), r.at("success") == "1"});
  auto basin = [](std::vector<std::pair<double, bool>> v) {
    std::sort(v.begin(), v.end());
    double b = 0;
    for (const auto& [th, ok] : v) {
      if (!ok) break;
      b = th;
    }
    return b;
  };
  EXPECT_EQ(basin(pts["linear"]), 60.0);
  EXPECT_GE(basin(pts["mujoco"]), 10.0);
  EXPECT_LE(basin(pts["mujoco"]), 20.0);
}

// --quick runs every experiment on MuJoCo too, smaller: one seed for the beyond-the-paper
// experiments and one lesion size for recovery; the full plan is as before.
TEST_F(Reproduce, QuickRunsEveryExperimentOnMujoco) {
  auto counts = [](bool quick) {
    ReproduceOptions o;
    o.quick = quick;
    o.backends = {BackendKind::kMujoco};
    std::map<std::string, int> n;
    for (const ExperimentRun& r : PlanRuns(o)) ++n[r.experiment];
    return n;
  };
  const std::map<std::string, int> quick = counts(true), full = counts(false);
  for (const std::string& e : ExperimentNames()) {
    EXPECT_GT(quick.count(e) ? quick.at(e) : 0, 0) << e;
    EXPECT_GT(full.count(e) ? full.at(e) : 0, 0) << e;
  }
  EXPECT_EQ(quick.at("recovery"), 3);  // 3 timings × 50 % × 1 seed × 1 subset
  EXPECT_EQ(quick.at("samples"), 4);   // 2 plants × 2 strategies × 1 seed
  EXPECT_EQ(quick.at("anneal"), 1);
  EXPECT_EQ(full.at("recovery"), 90);  // 3 timings × 3 sizes × 5 seeds × 2 subsets
  EXPECT_EQ(full.at("samples"), 20);
  EXPECT_EQ(full.at("anneal"), 5);
}

// Every run of every plan has its own journal key: a key shared by two different runs would let
// a resumed run take one's rows for the other's.
TEST_F(Reproduce, JournalKeysAreUniqueInEveryPlan) {
  for (bool quick : {true, false}) {
    ReproduceOptions o;
    o.quick = quick;
    o.backends = {BackendKind::kLinear, BackendKind::kMujoco};
    std::set<std::string> keys;
    const std::vector<ExperimentRun> runs = PlanRuns(o);
    for (const ExperimentRun& r : runs) {
      EXPECT_TRUE(keys.insert(r.key).second) << r.key;
      EXPECT_EQ(r.key.rfind(r.experiment + " ", 0), 0u) << r.key;
    }
    EXPECT_EQ(keys.size(), runs.size());
  }
  // The quick and the full gap study differ, so their keys do.
  ReproduceOptions q, f;
  q.quick = true;
  q.only = f.only = {"gap"};
  q.backends = f.backends = {BackendKind::kMujoco};
  EXPECT_NE(PlanRuns(q).at(0).key, PlanRuns(f).at(0).key);
}

// A run resumed from a journal with some records (one of them damaged) gives the same bytes as an
// uninterrupted one, and takes the verified records instead of computing them.
TEST_F(Reproduce, ResumedRunGivesTheSameTables) {
  const ReproduceStats whole = RunReproduce(Options("whole", {"discount", "lesion_timing"}, 2));
  EXPECT_EQ(whole.resumed, 0);
  ReproduceOptions o = Options("resumed", {"discount", "lesion_timing"}, 1);
  fs::create_directories(o.out);
  // A journal of a run killed after a few runs: its first five records, the fourth edited and
  // the fifth cut off.
  std::istringstream lines(Slurp(dir_ / "whole/journal.jsonl"));
  std::string text, line;
  for (int k = 0; k < 5 && std::getline(lines, line); ++k) {
    if (k == 3) line[line.find("\"tables\"") + 12] ^= 1;
    text += k == 4 ? line.substr(0, line.size() / 2) : line + "\n";
  }
  std::ofstream(fs::path(o.out) / "journal.jsonl", std::ios::binary) << text;
  const ReproduceStats r = RunReproduce(o);
  EXPECT_EQ(r.resumed, 3);
  EXPECT_EQ(r.journal.corrupt, 2u);
  EXPECT_EQ(r.runs, whole.runs);
  for (const char* f : {"lesion_timing.csv", "discount.csv", "discount_cost.csv", "journal.jsonl"})
    EXPECT_EQ(Slurp(dir_ / "whole" / f), Slurp(dir_ / "resumed" / f)) << f;
  auto strip = [](nlohmann::json m) {
    for (const char* k : {"wall_s", "runs_resumed", "mujoco_warnings"}) m.erase(k);
    return m;
  };
  const nlohmann::json mw = nlohmann::json::parse(Slurp(dir_ / "whole/manifest.json"));
  const nlohmann::json mr = nlohmann::json::parse(Slurp(dir_ / "resumed/manifest.json"));
  EXPECT_EQ(strip(mw), strip(mr));
  EXPECT_EQ(mr["runs_resumed"], 3);
  EXPECT_EQ(mw["files"]["discount.csv"], mr["files"]["discount.csv"]);

  // Records of another build (another fingerprint) are not trusted.
  std::string foreign = Slurp(dir_ / "whole/journal.jsonl");
  ReproduceOptions o2 = Options("foreign", {"threshold"}, 1);
  fs::create_directories(o2.out);
  std::ofstream(fs::path(o2.out) / "journal.jsonl", std::ios::binary)
      << Journal::RecordLine(PlanRuns(o2).at(0).key, "another build", nlohmann::json::parse(foreign.substr(17, foreign.find('\n') - 17))["value"]);
  const ReproduceStats r2 = RunReproduce(o2);
  EXPECT_EQ(r2.resumed, 0);
  EXPECT_EQ(r2.journal.mismatch, 1u);
}

// What a claim rests on beyond the paper's settings: nothing on the linear model; on MuJoCo the
// cart-pole's dependent defaults (W0 "paper", tol 1e-3) and a training range a caller set.
TEST(PaperDepartures, NameEverySettingThatIsNotThePapers) {
  auto settings = [](const char* plant, const char* backend, double theta0_max = 0) {
    Config c;
    c.Set("plant", plant);
    c.Set("backend", backend);
    if (theta0_max > 0) c.Set("theta0_max", theta0_max);
    return Resolve(c);
  };
  EXPECT_EQ(PaperDepartures(settings("cartpole", "linear")), nlohmann::json::object());
  EXPECT_EQ(PaperDepartures(settings("pointmass", "mujoco")), nlohmann::json::object());
  EXPECT_EQ(PaperDepartures(settings("cartpole", "mujoco", 2.0)),
            (nlohmann::json{{"W0", "paper"}, {"tol", 0.001}, {"theta0_max", 2.0}}));
  EXPECT_EQ(PaperDepartures(settings("cartpole", "linear", 3.0)), (nlohmann::json{{"theta0_max", 3.0}}));
}

TEST_F(Reproduce, UnknownExperimentIsRejected) {
  EXPECT_THROW(PlanRuns(Options("x", {"nonsense"}, 1)), std::invalid_argument);
}

}  // namespace
}  // namespace epinet
