// `epinet sweep` (studies/sweep.h): golden grid expansion (lists, ranges, zipped groups, dotted
// keys), seeds that depend on the point only, runs.csv independent of --jobs and of sharding +
// merge (byte comparisons), and a run's numbers equal to `epinet learn` of its config (oracle).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "epinet/core/error.h"
#include "epinet/core/io.h"
#include "epinet/studies/reproduce.h"
#include "epinet/studies/runner.h"
#include "epinet/studies/sweep.h"
#include "support/process.h"
#include "support/temp_dir.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

using test::Slurp;

std::string Cells(const SweepRun& r, const std::vector<std::string>& columns) {
  std::string s;
  for (const auto& c : columns) s += (s.empty() ? "" : " ") + c + "=" + SweepCell(r.values[c]);
  return s;
}

TEST(SweepGrid, GoldenExpansion) {
  const json grid = json::parse(R"({
    "base": {"plant": "pointmass", "n": 4, "T": 120, "lesion": {"at": 2}},
    "seeds": 2, "seed": 5,
    "axes": [{"lesion.units": [[0], [1, 3]]},
             {"zip": {"sigma2": [0.01, 0.1], "gamma": [0.99, 0.9]}},
             {"max_iter": {"range": [10, 30, 20]}}]})");
  const SweepPlan plan = PlanSweep(grid, "g.json");
  EXPECT_EQ(plan.columns, (std::vector<std::string>{"lesion.units", "gamma", "sigma2", "max_iter"}));
  ASSERT_EQ(plan.runs.size(), 16u);  // 2 × 2 × 2 points × 2 seeds
  std::vector<std::string> got;
  for (const auto& r : plan.runs) got.push_back(Cells(r, plan.columns) + " r" + std::to_string(r.replicate));
  const std::vector<std::string> golden = {
      "lesion.units=0 gamma=0.99 sigma2=0.01 max_iter=10 r0", "lesion.units=0 gamma=0.99 sigma2=0.01 max_iter=10 r1",
      "lesion.units=0 gamma=0.99 sigma2=0.01 max_iter=30 r0", "lesion.units=0 gamma=0.99 sigma2=0.01 max_iter=30 r1",
      "lesion.units=0 gamma=0.9 sigma2=0.1 max_iter=10 r0",   "lesion.units=0 gamma=0.9 sigma2=0.1 max_iter=10 r1",
      "lesion.units=0 gamma=0.9 sigma2=0.1 max_iter=30 r0",   "lesion.units=0 gamma=0.9 sigma2=0.1 max_iter=30 r1",
      "lesion.units=1;3 gamma=0.99 sigma2=0.01 max_iter=10 r0", "lesion.units=1;3 gamma=0.99 sigma2=0.01 max_iter=10 r1",
      "lesion.units=1;3 gamma=0.99 sigma2=0.01 max_iter=30 r0", "lesion.units=1;3 gamma=0.99 sigma2=0.01 max_iter=30 r1",
      "lesion.units=1;3 gamma=0.9 sigma2=0.1 max_iter=10 r0",   "lesion.units=1;3 gamma=0.9 sigma2=0.1 max_iter=10 r1",
      "lesion.units=1;3 gamma=0.9 sigma2=0.1 max_iter=30 r0",   "lesion.units=1;3 gamma=0.9 sigma2=0.1 max_iter=30 r1"};
  EXPECT_EQ(got, golden);
  // The dotted key lands inside the base's object, the rest of which stays.
  const SweepRun& r = plan.runs[9];
  EXPECT_EQ(r.config["lesion"], json::parse(R"({"at": 2, "units": [1, 3]})"));
  ASSERT_TRUE(r.settings.lesion.has_value());
  EXPECT_EQ(r.settings.lesion->units, (std::vector<int>{1, 3}));
  EXPECT_EQ(r.settings.lesion->at_episode, 2);
  EXPECT_EQ(r.settings.gamma, 0.99);
  EXPECT_EQ(r.settings.max_iter, 10);
  EXPECT_EQ(r.settings.T, 120);
  // Seeds: from the grid seed, the point's values and the replicate; the config carries it.
  EXPECT_EQ(r.settings.seed, SweepSeed(5, r.values, 1));
  EXPECT_EQ(r.config["seed"], r.settings.seed);
  EXPECT_NE(plan.runs[8].settings.seed, plan.runs[9].settings.seed);
  // Pinned (FNV-1a of "1|0|{\"n\":2}" computed independently in Python): changing it changes every sweep.
  EXPECT_EQ(SweepSeed(1, json{{"n", 2}}, 0), 1455963273u);
}

TEST(SweepGrid, SeedsDoNotDependOnOrder) {
  const json a = json::parse(R"({"base": {"T": 100, "n": 2}, "seeds": 3,
                                 "axes": [{"max_iter": [5, 6]}, {"sigma2": [0.01, 0.02]}]})");
  json b = a;
  b["axes"] = json::parse(R"([{"sigma2": [0.02, 0.01]}, {"max_iter": [6, 5]}])");
  const SweepPlan pa = PlanSweep(a, "a"), pb = PlanSweep(b, "b");
  std::map<std::string, std::uint64_t> seeds;
  for (const auto& r : pa.runs) seeds[r.values.dump() + std::to_string(r.replicate)] = r.settings.seed;
  ASSERT_EQ(pb.runs.size(), pa.runs.size());
  for (const auto& r : pb.runs) EXPECT_EQ(seeds.at(r.values.dump() + std::to_string(r.replicate)), r.settings.seed);
}

TEST(SweepGrid, RangesAndDerivedT) {
  auto values = [](const char* range) {
    const SweepPlan p = PlanSweep(json::parse(std::string(R"({"base": {"T": 400}, "axes": [{"n": {"range": )") + range + "}}]}"), "g");
    std::vector<int> v;
    for (const auto& r : p.runs) v.push_back(r.settings.n);
    return v;
  };
  EXPECT_EQ(values("[2, 10, 4]"), (std::vector<int>{2, 6, 10}));
  EXPECT_EQ(values("[2, 11, 4]"), (std::vector<int>{2, 6, 10}));
  EXPECT_EQ(values("[7, 3, -2]"), (std::vector<int>{7, 5, 3}));
  EXPECT_EQ(values("[3, 3]"), (std::vector<int>{3}));
  EXPECT_EQ(values("[3, 5]"), (std::vector<int>{3, 4, 5}));
  // T_per_p: T = round(r p) per point (p = (n'+n)(n'+n+1)/2, n' = 4 + n on the point mass).
  const SweepPlan p = PlanSweep(json::parse(R"({"T_per_p": 2, "axes": [{"n": [2, 40]}]})"), "g");
  EXPECT_EQ(p.runs[0].settings.T, 72);
  EXPECT_EQ(p.runs[1].settings.T, 7140);
}

TEST(SweepGrid, BadGridsNameTheProblem) {
  const std::vector<std::pair<const char*, const char*>> cases = {
      {R"({"axes": [{"nn": [1]}]})", "unknown config key \"nn\""},
      {R"({"axes": [{"lesion.when": [1]}]})", "lesion.when"},
      {R"({"axes": [{"n": []}]})", "axis \"n\": empty list"},
      {R"({"axes": [{"n": ["ten"]}]})", "config key \"n\" must be an integer"},
      {R"({"axes": [{"zip": {"n": [2, 3], "T": [100]}}]})", "differ in length"},
      {R"({"axes": [{"n": [2]}, {"n": [3]}]})", "axis \"n\" is given twice"},
      {R"({"axes": [{"lesion": [null]}, {"lesion.units": [[0]]}]})", "overlap"},
      {R"({"axes": [], "bogus": 1})", "unknown grid key \"bogus\""},
      {R"({"axes": [{"n": {"range": [2, 10, 0]}}]})", "step must not be 0"},
      {R"({"axes": [{"n": {"range": [10, 2, 1]}}]})", "is empty"},
      {R"({"axes": [{"n": {"range": [2.5, 10]}}]})", "integers"},
      {R"({"base": {"n": 4}})", "missing key \"axes\""},
      {R"({"seeds": 2, "axes": [{"seed": [1, 2]}]})", "use one of the two"},
      {R"({"T_per_p": 2, "axes": [{"T": [100]}]})", "T_per_p"},
      {R"({"base": {"lesion": 3}, "axes": [{"lesion.units": [[0]]}]})", "not an object"},
      {R"({"axes": [{"n": [2], "T": [100]}]})", "one key"},
      {R"({"axes": [{"joints": [["a,b"]]}]})", "CSV cell"},
  };
  for (const auto& [text, expect] : cases) {
    try {
      PlanSweep(json::parse(text), "grid.json");
      ADD_FAILURE() << "accepted " << text;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << text << " → " << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("grid.json: ", 0), 0u) << e.what();
    }
  }
}

class SweepRuns : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("epinet_sweep_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  SweepOutcome Run(const SweepPlan& plan, const std::string& name, int jobs, int shard = 0, int shards = 1) {
    SweepOptions o;
    o.out = (dir_ / name).string();
    o.staging = o.out;
    o.jobs = jobs;
    o.shard_index = shard;
    o.shard_count = shards;
    o.progress = false;
    return RunSweep(plan, o);
  }
  SweepPlan Plan() {
    return PlanSweep(json::parse(R"({"base": {"max_iter": 20}, "T_per_p": 2, "seeds": 2, "seed": 3,
                                     "axes": [{"n": [2, 3, 4]}, {"sigma2": [0.01, 0.1]}]})"),
                     "g");
  }
  fs::path dir_;
};

TEST_F(SweepRuns, IndependentOfJobsAndShards) {
  const SweepPlan plan = Plan();
  ASSERT_EQ(plan.runs.size(), 12u);
  const SweepOutcome one = Run(plan, "j1", 1);
  EXPECT_EQ(one.runs, 12u);
  EXPECT_EQ(one.failed, 0u);
  Run(plan, "j2", 2);
  const std::string ref = Slurp(dir_ / "j1/runs.csv");
  EXPECT_EQ(std::count(ref.begin(), ref.end(), '\n'), 13);
  EXPECT_EQ(ref, Slurp(dir_ / "j2/runs.csv"));
  // Three shards (with --jobs 2), given to merge out of order.
  for (int k = 0; k < 3; ++k) Run(plan, "s" + std::to_string(k), 2, k, 3);
  const json m = MergeShards({(dir_ / "s2").string(), (dir_ / "s0").string(), (dir_ / "s1").string()},
                             (dir_ / "merged").string());
  EXPECT_EQ(m["kind"], "sweep");
  EXPECT_EQ(ref, Slurp(dir_ / "merged/runs.csv"));
  WriteSweepSummary((dir_ / "j1").string());
  WriteSweepSummary((dir_ / "merged").string());
  EXPECT_EQ(Slurp(dir_ / "j1/summary.csv"), Slurp(dir_ / "merged/summary.csv"));
  // summary.csv: one row per point, the two seeds counted.
  const std::string summary = Slurp(dir_ / "j1/summary.csv");
  EXPECT_EQ(std::count(summary.begin(), summary.end(), '\n'), 7);
  EXPECT_NE(summary.find("\n2,0.01,2,2,0,,"), std::string::npos) << summary;
  // A shard of another grid does not merge.
  json other = plan.grid;
  other["seed"] = 4;
  const SweepPlan plan2 = PlanSweep(other, "g");
  Run(plan2, "t1", 1, 1, 3);
  try {
    MergeShards({(dir_ / "s0").string(), (dir_ / "t1").string(), (dir_ / "s2").string()}, (dir_ / "m3").string());
    ADD_FAILURE() << "merged shards of two grids";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("grid_digest"), std::string::npos) << e.what();
  }
}

// The oracle: a run's W_rel_err (and status, iterations) equal those of `epinet learn --config`
// with the run's config, the one a user would write by hand.
TEST_F(SweepRuns, RunEqualsEpinetLearn) {
  const SweepPlan plan = Plan();
  Run(plan, "j1", 2);
  std::ifstream in(dir_ / "j1/runs.csv");
  std::string header, line;
  std::getline(in, header);
  for (size_t id : {size_t{3}, size_t{10}}) {
    std::ifstream rows(dir_ / "j1/runs.csv");
    std::getline(rows, line);
    for (size_t k = 0; k <= id; ++k) std::getline(rows, line);
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
    // run,n,sigma2,replicate,seed,status,iterations,W_rel_err,...
    ASSERT_EQ(f[0], std::to_string(id));
    const fs::path cfg = dir_ / ("c" + std::to_string(id) + ".json");
    std::ofstream(cfg) << plan.runs[id].config.dump();
    const fs::path out = dir_ / ("learn" + std::to_string(id));
    const testing_support::Completed learn = testing_support::Run(
        {EPINET_BINARY, "learn", "--config", cfg.string(), "--out", out.string(), "--quiet"});
    ASSERT_EQ(learn.status, 0) << learn.err;
    const json res = ReadJsonFile((out / "result.json").string());
    EXPECT_EQ(f[4], std::to_string(plan.runs[id].settings.seed));
    EXPECT_EQ(f[5], res["status"].get<std::string>());
    EXPECT_EQ(f[6], std::to_string(res["iterations"].get<int>()));
    EXPECT_EQ(f[7], CsvNumber(res["W_rel_err"].get<double>())) << "run " << id;
  }
}

// --keep-runs: each run's learn output, the same run as its runs.csv row.
TEST_F(SweepRuns, KeepRunsWritesEachLearnOutput) {
  const SweepPlan plan = PlanSweep(json::parse(R"({"base": {"max_iter": 20}, "T_per_p": 2, "axes": [{"n": [2, 3]}]})"), "g");
  SweepOptions o;
  o.out = (dir_ / "k").string();
  o.staging = (dir_ / "k.staging").string();
  o.keep_runs = true;
  o.progress = false;
  RunSweep(plan, o);
  const std::string csv = Slurp(dir_ / "k.staging/runs.csv");
  for (int id : {0, 1}) {
    const json res = ReadJsonFile((dir_ / ("k.staging/runs/" + std::to_string(id)) / "result.json").string());
    const json cfg = ReadJsonFile((dir_ / ("k.staging/runs/" + std::to_string(id)) / "config.json").string());
    EXPECT_EQ(cfg["n"], 2 + id);
    EXPECT_EQ(cfg["seed"], plan.runs[id].settings.seed);
    EXPECT_NE(csv.find("\n" + std::to_string(id) + "," + std::to_string(2 + id) + ",0," +
                       std::to_string(plan.runs[id].settings.seed) + ",converged," +
                       std::to_string(res["iterations"].get<int>()) + "," + CsvNumber(res["W_rel_err"].get<double>()) + ","),
              std::string::npos)
        << csv;
  }
}

// A sweep started again over its own staging directory (a killed one, resumed) takes every
// journaled run: the same rows, timing.csv included (taken over, not measured again).
TEST_F(SweepRuns, SecondRunOverTheSameStagingTakesTheJournaledRuns) {
  const SweepPlan plan = Plan();
  Run(plan, "r", 2);
  const std::string runs = Slurp(dir_ / "r/runs.csv"), timing = Slurp(dir_ / "r/timing.csv");
  const SweepOutcome again = Run(plan, "r", 2);
  EXPECT_EQ(again.resumed, plan.runs.size());
  EXPECT_EQ(Slurp(dir_ / "r/runs.csv"), runs);
  EXPECT_EQ(Slurp(dir_ / "r/timing.csv"), timing);
}

// A record of a run that lacks one of its two rows (verified otherwise: checksum, fingerprint,
// schema) is not taken: the run is computed again.
TEST_F(SweepRuns, RecordWithoutItsTimingRowIsRedone) {
  const SweepPlan plan = Plan();
  Run(plan, "whole", 1);
  std::istringstream csv(Slurp(dir_ / "whole/runs.csv"));
  std::string line;
  std::getline(csv, line);
  std::getline(csv, line);  // run 0
  fs::create_directories(dir_ / "cut");
  std::ofstream(dir_ / "cut/journal.jsonl")
      << Journal::RecordLine("run 0", SweepJournalFingerprint(plan),
                             RunRecord("sweep", {{"runs", {line.substr(line.find(',') + 1)}}}));
  const SweepOutcome cut = Run(plan, "cut", 1);
  EXPECT_EQ(cut.resumed, 0u);
  EXPECT_EQ(Slurp(dir_ / "cut/runs.csv"), Slurp(dir_ / "whole/runs.csv"));
}

class SweepResume : public SweepRuns {
 protected:
  // A sweep into a fresh staging directory that, with `resume`, may take the finished set in
  // dir/finished (shard 1/1 of the plan).
  SweepOutcome Resume(const SweepPlan& plan, int shard, int shards) {
    SweepOptions o;
    o.out = (dir_ / "finished").string();
    o.staging = (dir_ / ("staging" + std::to_string(++n_))).string();
    o.shard_index = shard;
    o.shard_count = shards;
    o.resume = true;
    o.progress = false;
    return RunSweep(plan, o);
  }
  int n_ = 0;
};

TEST_F(SweepResume, FinishedSetOfTheSameGridBuildAndShardIsTaken) {
  const SweepPlan plan = Plan();
  Run(plan, "finished", 2);
  EXPECT_EQ(Resume(plan, 0, 1).resumed, plan.runs.size());
}

TEST_F(SweepResume, FinishedSetOfAnotherShardIsNotTaken) {
  const SweepPlan plan = Plan();
  Run(plan, "finished", 2);
  EXPECT_EQ(Resume(plan, 0, 2).resumed, 0u);
}

TEST_F(SweepResume, FinishedSetOfAnotherGridIsNotTaken) {
  const SweepPlan plan = Plan();
  json other = plan.grid;
  other["seed"] = 4;
  Run(PlanSweep(other, "g"), "finished", 2);
  EXPECT_EQ(Resume(plan, 0, 1).resumed, 0u);
}

}  // namespace
}  // namespace epinet
