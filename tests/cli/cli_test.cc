// The epinet executable end to end: outputs of a run, and bad input → exit 2, nothing written.
#include <gtest/gtest.h>

#include <algorithm>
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
  // max_iter 2 ends before convergence: exit 3, the outputs written.
  ASSERT_EQ(Epinet("learn --config " + cfg + " --plant pointmass --seed 9 --quiet --out " + (dir_ / "a").string()).status, 3);
  auto json_of = [](const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  };
  const nlohmann::json c = json_of(dir_ / "a/config.json");
  EXPECT_EQ(c["plant"], "pointmass");
  EXPECT_EQ(c["seed"], 9);
  EXPECT_EQ(c["T"], 420);
  EXPECT_EQ(c["max_iter"], 2);
  ASSERT_EQ(Epinet("learn --config " + (dir_ / "a/config.json").string() + " --quiet --out " + (dir_ / "b").string()).status, 3);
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


std::string ReadText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

size_t Lines(const std::string& text) { return static_cast<size_t>(std::count(text.begin(), text.end(), '\n')); }

// A learn run that diverges (the cart-pole from W0 = 0) ran and wrote its outputs: exit 3, not 0
// (success), 1 (a failure of the program) or 2 (bad input), one line on stderr saying why.
TEST_F(Cli, LearnThatDoesNotConvergeExitsThree) {
  const CliRun r = Epinet("learn --config " + Config(R"({"plant": "cartpole", "W0": "zero"})") + " --out " +
                          (dir_ / "run").string());
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_EQ(Lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("did not succeed: status diverged"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("task       FAILED"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir_ / "run" / "result.json"));
}

// --quiet prints nothing on success; a run that did not succeed still says so, in one line.
TEST_F(Cli, QuietLearnThatDoesNotConvergeSaysSoInOneLine) {
  const CliRun r = Epinet("learn --config " + Config(R"({"plant": "cartpole", "W0": "zero"})") + " --quiet --out " +
                          (dir_ / "run").string());
  EXPECT_EQ(r.status, 3);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(Lines(r.err), 1u) << r.err;
}

// Ending at max_iter is not convergence either.
TEST_F(Cli, LearnEndingAtMaxIterExitsThree) {
  const CliRun r = Epinet("learn --set max_iter=1 --quiet --out " + (dir_ / "run").string());
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find("status max_iter after 1 episodes"), std::string::npos) << r.err;
}

// A sweep that ran its grid exits 0 whatever its runs did (runs.csv holds the statuses);
// --fail-on-failed-run makes a run that did not converge exit 3.
TEST_F(Cli, SweepFailsOnAFailedRunOnlyWhenAsked) {
  const std::string grid = Config(R"({"base": {"plant": "cartpole", "W0": "zero"}, "axes": [{"n": [4]}]})");
  const CliRun plain = Epinet("sweep " + grid + " --no-plot --quiet --out " + (dir_ / "a").string());
  EXPECT_EQ(plain.status, 0) << plain.err;
  EXPECT_EQ(plain.err, "");
  const CliRun strict = Epinet("sweep " + grid + " --no-plot --quiet --fail-on-failed-run --out " + (dir_ / "b").string());
  EXPECT_EQ(strict.status, 3) << strict.err;
  EXPECT_NE(strict.err.find("1 of 1 runs did not converge"), std::string::npos) << strict.err;
  EXPECT_TRUE(fs::exists(dir_ / "b" / "runs.csv"));
}

TEST_F(Cli, SweepWhoseRunsConvergePassesTheFlag) {
  const std::string grid = Config(R"({"base": {"max_iter": 30}, "axes": [{"n": [2]}]})");
  const CliRun r = Epinet("sweep " + grid + " --no-plot --quiet --fail-on-failed-run --out " + (dir_ / "a").string());
  EXPECT_EQ(r.status, 0) << r.err;
}

// --set KEY=VALUE is the same key of a config file: the same config.json, byte for byte.
TEST_F(Cli, SetIsTheConfigFilesKey) {
  const std::string cfg = Config(R"({"plant": "cartpole", "n": 4, "physics": {"mp": 0.25}, "lesion": {"units": [1], "at": 2}})");
  ASSERT_EQ(Epinet("learn --config " + cfg + " --quiet --out " + (dir_ / "a").string()).status, 0);
  const CliRun r = Epinet("learn --set plant=cartpole --set n=4 --set physics.mp=0.25 --set "
                          "'lesion={\"units\": [1], \"at\": 2}' --quiet --out " + (dir_ / "b").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(ReadText(dir_ / "a" / "config.json"), ReadText(dir_ / "b" / "config.json"));
}

// --set comes after --config (it overrides the file's key) and before the flags.
TEST_F(Cli, SetOverridesTheConfigAndFlagsOverrideSet) {
  const std::string cfg = Config(R"({"n": 4, "seed": 5})");
  ASSERT_EQ(Epinet("learn --config " + cfg + " --set n=3 --set seed=6 --seed 7 --quiet --out " + (dir_ / "a").string()).status, 0);
  const nlohmann::json c = nlohmann::json::parse(ReadText(dir_ / "a" / "config.json"));
  EXPECT_EQ(c["n"], 3);
  EXPECT_EQ(c["seed"], 7);
}

// An unwritable output (an immutable directory) is found before the work: exit 2, nothing
// written. Needs chattr +i (root, a file system with the flag); skipped elsewhere.
TEST_F(Cli, ImmutableOutExitsTwoBeforeTheWork) {
  const fs::path out = dir_ / "frozen";
  fs::create_directories(out);
  if (testing_support::Run({"chattr", "+i", out.string()}).status != 0) GTEST_SKIP() << "chattr +i unavailable";
  const CliRun r = Epinet("learn --quiet --out " + out.string());
  testing_support::Run({"chattr", "-i", out.string()});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("cannot be replaced: it is immutable"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(out));
}

TEST_F(Cli, ImmutableOutputFileExitsTwoBeforeTheWork) {
  const fs::path out = dir_ / "frozen.json";
  std::ofstream(out) << "{}\n";
  if (testing_support::Run({"chattr", "+i", out.string()}).status != 0) GTEST_SKIP() << "chattr +i unavailable";
  const CliRun r = Epinet("linearize --plant cartpole --quiet --out " + out.string());
  testing_support::Run({"chattr", "-i", out.string()});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(ReadText(out), "{}\n");
}

// Every option of every subcommand that takes a value states its default in --help (a flag's
// default is off). CLI11 prints a captured default as TYPE=VALUE; the others say "default".
class HelpDefaults : public ::testing::TestWithParam<const char*> {};

TEST_P(HelpDefaults, EveryValueOptionStatesItsDefault) {
  const testing_support::Completed r = testing_support::RunWords(EPINET_BINARY, std::string(GetParam()) + " --help");
  ASSERT_EQ(r.status, 0);
  std::vector<std::pair<std::string, std::string>> options;  // name, its type and help text
  std::istringstream in(r.out.substr(r.out.find("Options:")));
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("  --", 0) == 0) options.push_back({line.substr(2, line.find(' ', 2) - 2), line});
    else if (!options.empty() && line.rfind("    ", 0) == 0) options.back().second += line;
  }
  ASSERT_FALSE(options.empty());
  for (const auto& [name, text] : options) {
    const bool takes_value = text.find(" TEXT") != std::string::npos || text.find(" INT") != std::string::npos ||
                             text.find(" FLOAT") != std::string::npos || text.find(" KEY=VALUE") != std::string::npos;
    if (!takes_value) continue;
    const bool captured = text.find("TEXT=") != std::string::npos || text.find("INT=") != std::string::npos ||
                          text.find("]=") != std::string::npos || text.find("}=") != std::string::npos ||
                          text.find("FLOAT=") != std::string::npos;
    EXPECT_TRUE(captured || text.find("default") != std::string::npos) << GetParam() << " " << name << ": " << text;
  }
}

INSTANTIATE_TEST_SUITE_P(Subcommands, HelpDefaults,
                         ::testing::Values("demo", "learn", "linearize", "gap", "reproduce", "sweep", "merge"));

}  // namespace
