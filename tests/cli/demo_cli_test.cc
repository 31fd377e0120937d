// `epinet demo --quick` end to end: the four runs converge to W* (thresholds per backend), the
// demo's runs are those of `epinet learn` (same W, bit for bit), the report's tables agree with
// the runs' own files, report.html holds its figures inline, and the two videos have the frames
// of 1 s at 10 fps; bad arguments exit 2 with one line and write nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "epinet/render/video_writer.h"
#include "support/process.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct CliRun {
  int status;
  std::string out, err;
};

using epinet::test::Slurp;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> v;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> v;
  std::stringstream ss(line);
  for (std::string x; std::getline(ss, x, ',');) v.push_back(x);
  return v;
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

std::string Probe(const fs::path& mp4) {
  return testing_support::Run({"ffprobe", "-v", "error", "-select_streams", "v:0", "-count_frames", "-show_entries",
                               "stream=nb_read_frames,width,height", "-of", "default=noprint_wrappers=1",
                               mp4.string()})
      .out;
}

class demo_cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("epinet_demo_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "work");
  }
  void TearDown() override {
    fs::remove_all(dir_);
  }
  // Runs `epinet ARGS` inside dir_/work, with the environment entries `env` ("NAME=value …").
  CliRun Epinet(const std::string& args, const std::string& env = "") {
    const testing_support::Completed r =
        testing_support::RunWords(EPINET_BINARY, args, (dir_ / "work").string(), testing_support::Words(env));
    return {r.status, r.out, r.err};
  }
  fs::path dir_;
};

TEST_F(demo_cli, QuickDemoLearnsReportsAndRenders) {
  if (epinet::render::FindExecutable("ffmpeg").empty()) GTEST_SKIP() << "no ffmpeg";
  const CliRun r = Epinet("demo --quick --out out --renders vids");
  ASSERT_EQ(r.status, 0) << r.err;
  const fs::path work = dir_ / "work", out = work / "out";

  // The runs: converged to W* of their reference map. Exact regression on the linear models and
  // on the MuJoCo point mass (linear physics); the MuJoCo cart-pole is nonlinear, its learned W
  // sits within the regression's floor of MuJoCo's W* (docs/method.md §6: 2.4e-3 for seed 1).
  const std::map<std::string, double> bound = {{"learn-pointmass-linear", 1e-10},
                                               {"learn-pointmass-mujoco", 1e-10},
                                               {"learn-cartpole-linear", 1e-10},
                                               {"learn-cartpole-mujoco", 1e-2}};
  std::map<std::string, json> result;
  for (const auto& [name, b] : bound) {
    SCOPED_TRACE(name);
    const json res = json::parse(Slurp(out / name / "result.json"));
    result[name] = res;
    EXPECT_EQ(res.at("status"), "converged");
    EXPECT_LT(res.at("W_rel_err").get<double>(), b);
    EXPECT_TRUE(res.at("task_success").get<bool>());
    const auto iters = Lines(Slurp(out / name / "iterations.csv"));
    EXPECT_EQ(iters.size(), res.at("iterations").get<size_t>() + 1);  // header + one row per episode
    EXPECT_NE(r.out.find("out/" + name + "/"), std::string::npos) << r.out;
  }
  EXPECT_GT(result["learn-cartpole-mujoco"]["W_rel_err"].get<double>(), 1e-6);  // not the linear model's W*

  // The demo's run is the one `epinet learn` makes with the same seed, bit for bit.
  const CliRun learn = Epinet("learn --plant pointmass --out solo --quiet");
  ASSERT_EQ(learn.status, 0) << learn.err;
  EXPECT_EQ(json::parse(Slurp(work / "solo" / "result.json")).at("W"), result["learn-pointmass-linear"].at("W"));

  // The report: one convergence row per episode of each run, its last error that of result.json.
  const fs::path rep = out / "report";
  const auto conv = Lines(Slurp(rep / "convergence.csv"));
  ASSERT_FALSE(conv.empty());
  EXPECT_EQ(conv[0], "run,plant,backend,seed,k,W_rel_err,J_ratio_minus_1,H_eval_err,dH_rel,status");
  std::map<std::string, std::vector<std::vector<std::string>>> by_run;
  for (size_t i = 1; i < conv.size(); ++i) {
    const auto f = Split(conv[i]);
    ASSERT_EQ(f.size(), 10u) << conv[i];
    by_run["learn-" + f[1] + "-" + f[2]].push_back(f);
  }
  ASSERT_EQ(by_run.size(), 4u);
  for (const auto& [name, rows] : by_run) {
    SCOPED_TRACE(name);
    EXPECT_EQ(rows.size(), result[name].at("iterations").get<size_t>());
    EXPECT_EQ(rows.back()[9], "converged");
    EXPECT_NEAR(std::stod(rows.back()[5]), result[name].at("W_rel_err").get<double>(),
                1e-12 * (1 + result[name].at("W_rel_err").get<double>()));
  }
  const json manifest = json::parse(Slurp(rep / "manifest.json"));
  EXPECT_EQ(manifest.at("runs_total"), 4);
  EXPECT_EQ(manifest.at("theta0_max_deg").at("cartpole,mujoco"), 2.0);
  const std::string md = Slurp(rep / "report.md"), html = Slurp(rep / "report.html");
  EXPECT_EQ(md.rfind("# epinet demo report", 0), 0u) << md.substr(0, 80);
  EXPECT_EQ(Count(md, "| **confirmed**"), 3u) << md;  // the exact three
  EXPECT_EQ(Count(md, "| **confirmed approximately**: trained at θ0 ≤ 2°"), 1u) << md;
  EXPECT_EQ(Count(md, "not reproduced"), 0u) << md;
  // Self-contained: the four figures inline, nothing fetched.
  EXPECT_EQ(Count(html, "<img src=\"data:image/png;base64,"), 4u);
  EXPECT_EQ(Count(html, "src=\"http"), 0u);
  EXPECT_NE(r.out.find("out/report/report.html"), std::string::npos) << r.out;

  // The videos: 1 s at 10 fps is 11 frames (t = 0 and ten steps), 160×120.
  for (const char* plant : {"pointmass", "cartpole"}) {
    SCOPED_TRACE(plant);
    const fs::path mp4 = work / "vids" / (std::string(plant) + ".mp4");
    ASSERT_TRUE(fs::is_regular_file(mp4));
    EXPECT_NE(r.out.find("vids/" + std::string(plant) + ".mp4 (11 frames"), std::string::npos) << r.out;
    if (!epinet::render::FindExecutable("ffprobe").empty()) {
      EXPECT_EQ(Probe(mp4), "width=160\nheight=120\nnb_read_frames=11\n");
    }
  }
  // Nothing else beside the outputs: no staging directories or lock files left.
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(work)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"out", "solo", "vids"}));
}

TEST_F(demo_cli, BadInputExits2AndWritesNothing) {
  for (const std::string args : {"demo --seed -1", "demo --seed 1.5", "demo --out ''", "demo --renders /dev/null/x",
                                 "demo --out /proc/none/x", "demo --quick --frames-only"}) {
    SCOPED_TRACE(args);
    const CliRun r = Epinet(args);
    EXPECT_EQ(r.status, 2);
    EXPECT_EQ(Count(r.err, "\n"), 1u) << r.err;
    EXPECT_EQ(r.err.rfind("epinet: error: ", 0), 0u) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_TRUE(fs::is_empty(dir_ / "work"));
  }
  // A directory of someone else's files is not replaced (the swap would delete them).
  fs::create_directories(dir_ / "foreign");
  { std::ofstream(dir_ / "foreign" / "notes.txt") << "mine\n"; }
  const CliRun r = Epinet("demo --quick --out " + (dir_ / "foreign").string() + " --renders vids");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("holds no epinet output set"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(dir_ / "work"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_ / "foreign"), fs::directory_iterator{}), 1);
  EXPECT_TRUE(fs::is_regular_file(dir_ / "foreign" / "notes.txt"));
}

// A report step that fails is a failure (exit 1, one line): the demo writes nothing, reproduce
// keeps its CSVs (they stand without the report) but does not claim success.
TEST_F(demo_cli, FailedReportStepExitsNonZero) {
  const std::string no_python = "EPINET_PYTHON=/bin/false";
  CliRun r = Epinet("demo --quick --out out --renders vids", no_python);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(r.err, "epinet: failed: the report step failed: scripts/report.py exited with status 1 (nothing was "
                   "written to out/)\n");
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_TRUE(fs::is_empty(dir_ / "work"));
  r = Epinet("reproduce --quick --only threshold --backends linear --jobs 1 --quiet --out rep", no_python);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(r.err, "epinet: failed: the report step failed: scripts/report.py exited with status 1 (the CSVs are in "
                   "rep/)\n");
  EXPECT_TRUE(fs::is_regular_file(dir_ / "work" / "rep" / "threshold.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "work" / "rep" / "report.md"));
}

}  // namespace
