// `epinet render` end to end: MP4 + PNG frames of a learned policy and of the learning
// episodes for both plants (small and short), and bad arguments → exit 2 with a one-line
// message and nothing written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "epinet/render/png_io.h"
#include "epinet/render/video_writer.h"
#include "support/process.h"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int status;
  std::string out, err;
};

// The suite name starts with "render" so that `ctest -R render` selects it.
class render_cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("epinet_render_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
            "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "work");
    logs_ = dir_.string() + ".logs";
    fs::create_directories(logs_);
  }
  void TearDown() override {
    fs::remove_all(dir_);
    fs::remove_all(logs_);
  }
  // Runs `epinet render ARGS` inside dir_/work (so default outputs land there), with the
  // environment entries `env` ("NAME=value …").
  CliRun Render(const std::string& args, const std::string& env = "") {
    const testing_support::Completed r = testing_support::RunWords(EPINET_BINARY, "render " + args,
                                                                   (dir_ / "work").string(), testing_support::Words(env));
    return {r.status, r.out, r.err};
  }
  // Runs `epinet learn ARGS` inside dir_/work; its exit status.
  int Learn(const std::string& args) {
    return testing_support::RunWords(EPINET_BINARY, "learn " + args, (dir_ / "work").string()).status;
  }
  bool WorkIsEmpty() const { return fs::is_empty(dir_ / "work"); }
  fs::path dir_, logs_;
};

// A quick render: 64×48, 10 fps, 1 s.
const char* kSmall = " --width 64 --height 48 --fps 10 --duration 1 --quiet";

int CountFrames(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ".png";
  return n;
}

std::string Probe(const fs::path& mp4) {
  return testing_support::Run({"ffprobe", "-v", "error", "-select_streams", "v:0", "-count_frames", "-show_entries",
                               "stream=nb_read_frames,width,height", "-of", "default=noprint_wrappers=1",
                               mp4.string()})
      .out;
}

TEST_F(render_cli, PolicyOfBothPlantsToMp4AndFrames) {
  const bool have_ffmpeg = !epinet::render::FindExecutable("ffmpeg").empty();
  for (const std::string plant : {"cartpole", "pointmass"}) {
    const std::string frames = plant + "_frames";
    const std::string out = have_ffmpeg ? " --out " + plant + ".mp4" : "";
    const CliRun r = Render("--plant " + plant + kSmall + " --frames " + frames + out);
    ASSERT_EQ(r.status, 0) << r.err;
    const fs::path fdir = dir_ / "work" / frames;
    EXPECT_EQ(CountFrames(fdir), 11) << plant;  // t = 0, 0.1, …, 1.0
    const epinet::render::Image img = epinet::render::ReadPng((fdir / "frame_000005.png").string());
    EXPECT_EQ(img.width, 64);
    EXPECT_EQ(img.height, 48);
    EXPECT_GT(epinet::render::PixelVariance(img), 50.0);
    if (have_ffmpeg && !epinet::render::FindExecutable("ffprobe").empty()) {
      const std::string p = Probe(dir_ / "work" / (plant + ".mp4"));
      EXPECT_NE(p.find("nb_read_frames=11"), std::string::npos) << p;
      EXPECT_NE(p.find("width=64"), std::string::npos) << p;
    }
  }
}

TEST_F(render_cli, LearningEpisodesBackToBackWithTitleCards) {
  const CliRun r = Render(std::string("--plant pointmass --episodes learning --lesion 0,3 --lesion-at 2") + kSmall +
                          " --frames frames");
  ASSERT_EQ(r.status, 0) << r.err;
  // Every episode: a 1.2 s card (12 frames at 10 fps) and 11 frames; the point mass converges
  // in about 10 episodes.
  const int frames = CountFrames(dir_ / "work" / "frames");
  EXPECT_EQ(frames % 23, 0) << frames;
  EXPECT_GE(frames / 23, 5);
}

TEST_F(render_cli, DefaultOutputGoesToRenders) {
  if (epinet::render::FindExecutable("ffmpeg").empty()) GTEST_SKIP() << "no ffmpeg";
  const CliRun r = Render(std::string("--plant cartpole --lesion 1") + kSmall);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "work" / "renders" / "cartpole-lesion.mp4"));
}

// ffmpeg reads a leading "-" as an option and "NAME:" as a protocol: such names are written as
// plain files of that name.
TEST_F(render_cli, VideoNamesThatLookLikeOptionsOrProtocolsArePlainFiles) {
  if (epinet::render::FindExecutable("ffmpeg").empty()) GTEST_SKIP() << "no ffmpeg";
  for (const char* name : {"-dash.mp4", "pipe:1.mp4"}) {
    const CliRun r = Render(std::string("--plant pointmass --out=") + name + kSmall);
    ASSERT_EQ(r.status, 0) << name << ": " << r.err;
    EXPECT_GT(fs::file_size(dir_ / "work" / name), 0u) << name;
    EXPECT_EQ(r.out, "") << name;
  }
}

TEST_F(render_cli, BadArgumentsExit2WithOneLineAndWriteNothing) {
  const fs::path blocker = logs_ / "a_file";
  std::ofstream(blocker) << "x";
  const std::string cases[] = {
      "--plant cartpole --camera nosuchcamera",
      "--plant cartpole --width 0",
      "--plant pointmass --height -4",
      "--plant cartpole --width 65 --height 48",           // odd size for H.264
      "--plant cartpole --out /proc/epinet_no/x.mp4",      // unwritable path
      "--plant cartpole --out " + blocker.string() + "/x.mp4",
      "--plant cartpole --frames " + blocker.string(),
      "--plant cartpole --out video.avi",
      "--plant cartpole --fps 0",
      "--plant cartpole --lesion 2,x",
      "--plant cartpole --lesion 10",                      // n = 10: units 0…9
      "--plant cartpole --model no_such_model.xml",
      "--plant cartpole --policy no_such_result.json",
      "--plant pendulum",
      "--plant cartpole --episodes first",
  };
  for (const std::string& args : cases) {
    const CliRun r = Render(args + " --width 64 --height 48 --duration 0.5");
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    EXPECT_TRUE(WorkIsEmpty()) << args;
  }
}

TEST_F(render_cli, MissingFfmpegIsAClearErrorButFramesStillWork) {
  // PATH without ffmpeg (sh is found through its absolute path).
  const fs::path empty_bin = logs_ / "bin";
  fs::create_directories(empty_bin);
  const std::string env = "PATH='" + empty_bin.string() + "'";
  CliRun r = Render(std::string("--plant cartpole") + kSmall + " --out v.mp4", env);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("ffmpeg not found"), std::string::npos) << r.err;
  EXPECT_TRUE(WorkIsEmpty());
  r = Render(std::string("--plant cartpole") + kSmall + " --frames f", env);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(CountFrames(dir_ / "work" / "f"), 11);
}

TEST_F(render_cli, RendersAPolicyFromALearnResult) {
  const fs::path run = logs_ / "run";
  ASSERT_EQ(Learn("--plant cartpole --seed 4 --quiet --out '" + run.string() + "'"), 0);
  const CliRun r =
      Render("--plant cartpole --policy '" + (run / "result.json").string() + "' --theta0 8" + kSmall + " --frames f");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(CountFrames(dir_ / "work" / "f"), 11);
  // A cart-pole result is not a point-mass policy.
  const CliRun bad = Render("--plant pointmass --policy '" + (run / "result.json").string() + "'" + kSmall +
                            " --frames g");
  EXPECT_EQ(bad.status, 2) << bad.err;
  EXPECT_FALSE(fs::exists(dir_ / "work" / "g"));
}

// A generic MJCF model's policy renders from its learn result (docs/method.md §9); without
// --policy it is a one-line error.
TEST_F(render_cli, RendersAGenericMjcfPolicy) {
  const fs::path run = logs_ / "mjcf";
  const std::string model = std::string(EPINET_SOURCE_DIR) + "/tests/data/mjcf/rk4_pendulum.xml";
  ASSERT_EQ(Learn("--model '" + model + "' --quiet --out '" + run.string() + "'"), 0);
  const CliRun r = Render("--plant mjcf --policy '" + (run / "result.json").string() + "' --model '" + model +
                          "' --theta0 3" + kSmall + " --frames f");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(CountFrames(dir_ / "work" / "f"), 11);
  const epinet::render::Image img = epinet::render::ReadPng((dir_ / "work" / "f" / "frame_000005.png").string());
  EXPECT_GT(epinet::render::PixelVariance(img), 50.0);
  const CliRun bad = Render("--plant mjcf" + std::string(kSmall) + " --frames g");
  EXPECT_EQ(bad.status, 2) << bad.err;
  EXPECT_NE(bad.err.find("needs --policy"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir_ / "work" / "g"));
}

// Without --plant the policy's config.json gives the plant, and the MuJoCo model it was learned
// on; a --plant that contradicts the policy is an error naming both.
TEST_F(render_cli, PlantAndModelComeFromThePolicy) {
  const fs::path run = logs_ / "pm", model = logs_ / "my_pointmass.xml";
  fs::copy_file(fs::path(EPINET_SOURCE_DIR) / "models" / "pointmass.xml", model);
  ASSERT_EQ(Learn("--plant pointmass --backend mujoco --model '" + model.string() + "' --quiet --out '" +
                  run.string() + "'"),
            0);
  const std::string policy = " --policy '" + (run / "result.json").string() + "'";
  CliRun r = Render(policy + " --width 64 --height 48 --fps 10 --duration 1 --frames f");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("epinet render: pointmass, policy from ", 0), 0u) << r.out;
  EXPECT_EQ(CountFrames(dir_ / "work" / "f"), 11);
  // The model is the one of the run: without it the render fails naming it; --model overrides.
  fs::remove(model);
  r = Render(policy + kSmall + " --frames g");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("my_pointmass.xml"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "work" / "g"));
  r = Render(policy + " --model '" + (fs::path(EPINET_SOURCE_DIR) / "models" / "pointmass.xml").string() + "'" +
             kSmall + " --frames g");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(CountFrames(dir_ / "work" / "g"), 11);
  r = Render("--plant cartpole" + policy + kSmall + " --frames h");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "epinet: error: --plant cartpole conflicts with --policy " + (run / "result.json").string() +
                       ", a pointmass policy\n");
  EXPECT_FALSE(fs::exists(dir_ / "work" / "h"));
}

}  // namespace
