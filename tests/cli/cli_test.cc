// The epinet executable end to end: outputs of a run, and bad input → exit 2, nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/process.h"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int status;
  std::string err, out;
};

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("epinet_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  CliRun Epinet(const std::string& args) {
    const testing_support::Completed r = testing_support::RunWords(EPINET_BINARY, args);
    return {r.status, r.err, r.out};
  }
  std::string Config(const std::string& text) {
    const fs::path p = dir_ / ("config" + std::to_string(configs_++) + ".json");
    std::ofstream(p) << text;
    return p.string();
  }
  fs::path dir_;
  int configs_ = 0;
};

TEST_F(Cli, LearnWritesAllOutputs) {
  const fs::path out = dir_ / "run";
  const CliRun r = Epinet("learn --plant cartpole --seed 3 --quiet --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f : {"config.json", "problem.json", "iterations.csv", "result.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  std::ifstream res(out / "result.json");
  const nlohmann::json j = nlohmann::json::parse(res);
  EXPECT_EQ(j["status"], "converged");
  EXPECT_LE(j["W_rel_err"].get<double>(), 1e-8);
  EXPECT_TRUE(j["task_success"].get<bool>());
  EXPECT_EQ(j["W"].size(), 10u);
  EXPECT_EQ(j["W"][0].size(), 14u);
  std::ifstream csv(out / "iterations.csv");
  std::string header;
  std::getline(csv, header);
  for (const char* col : {"k", "W_rel_err", "dH_rel", "H_eval_err", "episode_cost", "seconds", "gamma", "samples"})
    EXPECT_NE(header.find(col), std::string::npos) << col;
  std::ifstream cfg(out / "config.json");
  const nlohmann::json c = nlohmann::json::parse(cfg);
  EXPECT_EQ(c["seed"], 3);
  EXPECT_EQ(c["T"], 400);
  std::ifstream prob(out / "problem.json");
  const nlohmann::json p = nlohmann::json::parse(prob);
  for (const char* k : {"plant", "n", "m", "dt", "gamma", "T", "sigma2", "seed", "A", "B", "Q", "R", "W0", "b"})
    EXPECT_TRUE(p.contains(k)) << k;
  // No temporary files are left behind.
  for (const auto& e : fs::directory_iterator(out)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos);
}

TEST_F(Cli, SameConfigSameBytes) {
  ASSERT_EQ(Epinet("learn --plant pointmass --seed 8 --quiet --out " + (dir_ / "a").string()).status, 0);
  ASSERT_EQ(Epinet("learn --plant pointmass --seed 8 --quiet --out " + (dir_ / "b").string()).status, 0);
  auto read = [](const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  auto without_timing = [&](const fs::path& p) {
    nlohmann::json j = nlohmann::json::parse(read(p));
    j.erase("wall_s");
    j.erase("learn_s");
    return j.dump();
  };
  EXPECT_EQ(read(dir_ / "a/problem.json"), read(dir_ / "b/problem.json"));
  EXPECT_EQ(read(dir_ / "a/config.json"), read(dir_ / "b/config.json"));
  EXPECT_EQ(without_timing(dir_ / "a/result.json"), without_timing(dir_ / "b/result.json"));
}

// Flags override the config file, key by key; the config's other keys stay (README "The command
// line"). config.json records what ran, and running it again repeats the run.
TEST_F(Cli, FlagsOverrideTheConfigFile) {
  const std::string cfg = Config("{\"plant\": \"cartpole\", \"seed\": 5, \"T\": 420, \"max_iter\": 2}");
  ASSERT_EQ(Epinet("learn --config " + cfg + " --plant pointmass --seed 9 --quiet --out " + (dir_ / "a").string()).status, 0);
  auto json_of = [](const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  };
  const nlohmann::json c = json_of(dir_ / "a/config.json");
  EXPECT_EQ(c["plant"], "pointmass");
  EXPECT_EQ(c["seed"], 9);
  EXPECT_EQ(c["T"], 420);
  EXPECT_EQ(c["max_iter"], 2);
  ASSERT_EQ(Epinet("learn --config " + (dir_ / "a/config.json").string() + " --quiet --out " + (dir_ / "b").string()).status, 0);
  EXPECT_EQ(json_of(dir_ / "b/config.json"), c);
  nlohmann::json ra = json_of(dir_ / "a/result.json"), rb = json_of(dir_ / "b/result.json");
  EXPECT_EQ(ra["W"], rb["W"]);
}

TEST_F(Cli, BadInputExitsTwoAndWritesNothing) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"learn --plant pendulum", "pendulum"},
      {"learn --config " + Config("{\"T\": 100}"), "below the number of unknowns"},
      {"learn --config " + Config("{\"gamma\": 0}"), "gamma"},
      {"learn --config " + Config("{\"n\": 10,"), "malformed JSON"},
      {"learn --config " + Config("{\"nn\": 10}"), "unknown config key \"nn\""},
      {"learn --config " + Config("{\"dt\": \"fast\"}"), "\"dt\" must be a number"},
      {"learn --config " + Config("{\"plant\": \"cartpole\", \"W0\": [[1, 2]]}"), "W0 has shape 1×2"},
      {"learn --config " + Config("{\"plant\": \"rocket\"}"), "unknown plant \"rocket\""},
      {"learn --config /nonexistent/config.json", "cannot read config file"},
      {"learn --seed -4", "seed"},
      {"frobnicate", ""},
  };
  for (const auto& [args, needle] : cases) {
    const fs::path out = dir_ / "out";
    const CliRun r = Epinet(args + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  std::ofstream(dir_ / "plainfile") << "x";
  const CliRun unwritable = Epinet("learn --out " + (dir_ / "plainfile" / "out").string());
  EXPECT_EQ(unwritable.status, 2) << unwritable.err;
  EXPECT_NE(unwritable.err.find("cannot create output directory"), std::string::npos) << unwritable.err;
}

TEST_F(Cli, HelpListsTheKeys) {
  EXPECT_EQ(Epinet("--help").status, 0);
  const CliRun help = Epinet("learn --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("--plant"), std::string::npos);
  EXPECT_NE(help.out.find("lesion"), std::string::npos);
}

}  // namespace
