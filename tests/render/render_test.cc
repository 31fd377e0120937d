// The offscreen renderer (src/render): frames of both plants decode as PNG of the requested
// size, are not blank, change when the body moves; MP4s have the expected frame count and
// size (where ffmpeg/ffprobe exist); bad settings are ConfigErrors before anything is written.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "epinet/render/episode_renderer.h"
#include "epinet/render/episode_video.h"
#include "epinet/render/png_io.h"
#include "epinet/render/video_writer.h"
#include "support/plant_view.h"
#include "support/process.h"

namespace epinet::render {
namespace {

namespace fs = std::filesystem;

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;

std::string FixturePath(const std::string& name) { return std::string(EPINET_SOURCE_DIR) + "/tests/data/" + name; }

ModelPtr LoadFixture(const std::string& name) {
  const std::string path = FixturePath(name);
  char err[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
  EXPECT_NE(m, nullptr) << path << ": " << err;
  return ModelPtr(m);
}

// An episode of `seconds` recorded at `fps` from the substeps of a passive/forced rollout:
// the cart-pole falls from θ0 = 0.3 rad; the point mass is pushed towards (1, 0). x is a made-
// up activity pattern (the renderer only displays it).
RecordedEpisode Simulate(const mjModel* m, bool cartpole, double seconds, double fps, int n = 6) {
  mjData* d = mj_makeData(m);
  if (cartpole) d->qpos[1] = 0.3;
  RecordedEpisode ep;
  ep.title = cartpole ? "test cart-pole" : "test point mass";
  ep.k = 2;
  ep.lesion = {1, 4};
  const int substeps_per_frame = static_cast<int>(std::lround(1.0 / (fps * m->opt.timestep)));
  const int frames = static_cast<int>(std::lround(seconds * fps)) + 1;
  for (int f = 0; f < frames; ++f) {
    RecordedFrame fr;
    fr.time = d->time;
    fr.qpos = Eigen::Map<const Eigen::VectorXd>(d->qpos, m->nq);
    fr.x.resize(n);
    for (int i = 0; i < n; ++i) fr.x(i) = std::sin(0.7 * i + 3.0 * d->time);
    ep.frames.push_back(fr);
    for (int s = 0; s < substeps_per_frame; ++s) {
      if (!cartpole) {
        d->ctrl[0] = 3.0;
        d->ctrl[1] = 0.8;
      }
      mj_step(m, d);
    }
  }
  mj_deleteData(d);
  return ep;
}

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/epinet_render_test_XXXXXX";
    path_ = ::mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

RenderSettings Small(int w = 96, int h = 72) {
  RenderSettings s;
  s.width = w;
  s.height = h;
  return s;
}

constexpr double kMinVariance = 50.0;  // a blank or single-colour frame has 0
constexpr double kMinMotion = 0.1;     // mean |Δ| per channel value between moving frames (0 if equal)

struct PlantCase {
  const char* fixture;
  std::string kind;
};

// Suite names start with "render" so that `ctest -R render` selects them.
class render_plants : public ::testing::TestWithParam<PlantCase> {};

TEST_P(render_plants, PngFramesHaveSizeContentAndMotion) {
  ModelPtr m = LoadFixture(GetParam().fixture);
  ASSERT_TRUE(m);
  const bool cart = GetParam().kind == "cartpole";
  const std::vector<RecordedEpisode> eps = {Simulate(m.get(), cart, 0.6, 10.0)};
  EpisodeRenderer r(m.get(), testing::ViewOf(GetParam().kind, m.get()), Small());
  r.FrameEpisodes(eps);
  TempDir tmp;
  OutputSettings out;
  out.frames_dir = tmp.path() + "/frames";
  out.fps = 10.0;
  const RenderStats st = RenderEpisodes(r, eps, out);
  ASSERT_EQ(st.frames, static_cast<long long>(eps[0].frames.size()));
  const Image first = ReadPng(out.frames_dir + "/frame_000000.png");
  const Image last = ReadPng(out.frames_dir + "/frame_000006.png");
  EXPECT_FALSE(fs::exists(out.frames_dir + "/frame_000007.png"));
  for (const Image* img : {&first, &last}) {
    EXPECT_EQ(img->width, 96);
    EXPECT_EQ(img->height, 72);
    EXPECT_GT(PixelVariance(*img), kMinVariance);
  }
  EXPECT_GT(MeanAbsDifference(first, last), kMinMotion);
}

TEST_P(render_plants, SceneAloneChangesWhenTheBodyMoves) {
  ModelPtr m = LoadFixture(GetParam().fixture);
  ASSERT_TRUE(m);
  const bool cart = GetParam().kind == "cartpole";
  const RecordedEpisode ep = Simulate(m.get(), cart, 0.6, 10.0);
  EpisodeRenderer r(m.get(), testing::ViewOf(GetParam().kind, m.get()), Small());
  r.FrameEpisodes({ep});
  const Image a = r.RenderScene(ep.frames.front().qpos);
  const Image b = r.RenderScene(ep.frames.back().qpos);
  const Image a2 = r.RenderScene(ep.frames.front().qpos);
  EXPECT_GT(PixelVariance(a), kMinVariance);
  EXPECT_GT(MeanAbsDifference(a, b), kMinMotion);
  EXPECT_EQ(MeanAbsDifference(a, a2), 0.0) << "rendering the same qpos twice must give the same image";
}

INSTANTIATE_TEST_SUITE_P(Plants, render_plants,
                         ::testing::Values(PlantCase{"render_cartpole.xml", "cartpole"},
                                           PlantCase{"render_pointmass.xml", "pointmass"}),
                         [](const auto& info) {
                           return std::string(info.param.kind == "cartpole" ? "CartPole" : "PointMass");
                         });

TEST(render, RowsAreTopDown) {
  // A camera looking at the cart-pole from the side puts the floor (below the rail) in the
  // bottom rows and the background in the top rows; after the flip the floor's grey must be at
  // the bottom of the image.
  ModelPtr m = LoadFixture("render_cartpole.xml");
  ASSERT_TRUE(m);
  m->vis.headlight.ambient[0] = m->vis.headlight.ambient[1] = m->vis.headlight.ambient[2] = 0.5f;
  RenderSettings s = Small(64, 64);
  s.camera = "side";
  EpisodeRenderer r(m.get(), testing::ViewOf("cartpole", m.get()), s);
  const Image img = r.RenderScene(Eigen::VectorXd::Zero(m->nq));
  auto row_mean = [&](int y) {
    double sum = 0;
    for (int x = 0; x < img.width * 3; ++x) sum += img.row(y)[x];
    return sum / (img.width * 3);
  };
  // Background (MuJoCo's default clear colour is black) on top, lit floor at the bottom.
  EXPECT_LT(row_mean(0), row_mean(img.height - 1));
}

// A generic model with neither lights nor geoms (tests/data/mjcf/off_axis_pole.xml: inertials
// only) is drawn as its bodies' inertia boxes under the raised headlight (docs/method.md §9):
// the scene is not black, the pole box is lit (bright) pixels, and it moves with the hinge.
TEST(render, GenericModelWithoutLightsOrGeomsIsVisibleAndFramed) {
  ModelPtr m = LoadFixture("mjcf/off_axis_pole.xml");
  ASSERT_TRUE(m);
  ASSERT_EQ(m->nlight, 0);
  ASSERT_EQ(m->ngeom, 0);
  const RenderSettings s = Small(96, 72);
  EpisodeRenderer r(m.get(), testing::ViewOf("mjcf", m.get(), FixturePath("mjcf/off_axis_pole.xml")), s);
  const Image up = r.RenderScene(Eigen::Vector2d(0.0, 0.0));
  // The boxes sit in the middle of the frame: count bright pixels there and at the edges.
  auto bright = [](const Image& img, int x0, int x1) {
    int n = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = x0; x < x1; ++x) {
        const std::uint8_t* p = img.row(y) + 3 * x;
        if (p[0] + p[1] + p[2] > 150) ++n;
      }
    return n;
  };
  const int w = up.width;
  EXPECT_GT(bright(up, w / 3, 2 * w / 3), up.height * w / 3 / 100);  // > 1 % of the middle third lit (measured 50 of 2304)
  EXPECT_EQ(bright(up, 0, w / 10) + bright(up, w - w / 10, w), 0);  // framed: nothing at the sides
  const Image tilted = r.RenderScene(Eigen::Vector2d(0.0, 0.3));
  EXPECT_GT(MeanAbsDifference(up, tilted), 0.5);
}

TEST(render, LesionedUnitsAreDrawnApart) {
  // The same frame with and without a lesion: the network bars (the bottom ~22 % of the frame)
  // of lesioned units are drawn grey, so the bar panel differs (the info text at the top names
  // the lesion too, which alone would not show that the bars know).
  ModelPtr m = LoadFixture("render_cartpole.xml");
  ASSERT_TRUE(m);
  RecordedEpisode ep = Simulate(m.get(), true, 0.2, 10);
  EpisodeRenderer r(m.get(), testing::ViewOf("cartpole", m.get()), Small(160, 120));
  ep.lesion = {};
  const Image intact = r.RenderFrame(ep, 1, 1.0);
  ep.lesion = {1, 4};
  const Image lesioned = r.RenderFrame(ep, 1, 1.0);
  ASSERT_EQ(intact.rgb.size(), lesioned.rgb.size());
  long differing = 0;
  for (int y = intact.height * 4 / 5; y < intact.height; ++y)
    for (int x = 0; x < intact.width * 3; ++x) differing += intact.row(y)[x] != lesioned.row(y)[x];
  EXPECT_GT(differing, 20) << "the lesioned units' bars look like the intact ones";
}

TEST(render, NamedCameraAndFreeCameraWork) {
  ModelPtr m = LoadFixture("render_cartpole.xml");
  ASSERT_TRUE(m);
  for (const char* cam : {"side", "free", "auto"}) {
    RenderSettings s = Small();
    s.camera = cam;
    EpisodeRenderer r(m.get(), testing::ViewOf("cartpole", m.get()), s);
    EXPECT_GT(PixelVariance(r.RenderScene(Eigen::VectorXd::Zero(m->nq))), kMinVariance) << cam;
  }
}

TEST(render, BadSettingsAreConfigErrors) {
  ModelPtr cart = LoadFixture("render_cartpole.xml");
  ModelPtr pm = LoadFixture("render_pointmass.xml");
  ASSERT_TRUE(cart && pm);
  RenderSettings s = Small();
  s.camera = "nosuchcamera";
  try {
    EpisodeRenderer r(cart.get(), testing::ViewOf("cartpole", cart.get()), s);
    ADD_FAILURE() << "unknown camera accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("nosuchcamera"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("side"), std::string::npos) << "should list the model's cameras";
  }
  EXPECT_THROW(EpisodeRenderer(cart.get(), testing::ViewOf("cartpole", cart.get()), Small(0, 72)), ConfigError);
  EXPECT_THROW(EpisodeRenderer(cart.get(), testing::ViewOf("cartpole", cart.get()), Small(96, -1)), ConfigError);
  EXPECT_THROW(EpisodeRenderer(cart.get(), testing::ViewOf("cartpole", cart.get()), Small(kMaxFrameSize + 1, 72)), ConfigError);
  // The cart-pole has one slide: not a point mass (the plant's mapping refuses it).
  EXPECT_THROW(testing::ViewOf("pointmass", cart.get()), ConfigError);
  EXPECT_THROW(testing::ViewOf("cartpole", pm.get()), ConfigError);
}

TEST(render, CheckOutputsRejectsUnwritablePathsAndWritesNothing) {
  TempDir tmp, other;
  const std::string file = other.path() + "/a_file";
  std::fclose(std::fopen(file.c_str(), "w"));
  OutputSettings out;
  out.video_path = "/proc/epinet_cannot_write_here/x.mp4";
  EXPECT_THROW(CheckOutputs(out, 96, 72), ConfigError);
  out.video_path = file + "/x.mp4";  // a regular file where a directory should be
  EXPECT_THROW(CheckOutputs(out, 96, 72), ConfigError);
  out.video_path = tmp.path();
  EXPECT_THROW(CheckOutputs(out, 96, 72), ConfigError);
  out.video_path = tmp.path() + "/video.avi";
  EXPECT_THROW(CheckOutputs(out, 96, 72), ConfigError);
  out.video_path = tmp.path() + "/odd.mp4";
  EXPECT_THROW(CheckOutputs(out, 95, 72), ConfigError);
  out.video_path.clear();
  EXPECT_THROW(CheckOutputs(out, 96, 72), ConfigError) << "no output at all";
  out.frames_dir = "/proc/epinet_no/frames";
  EXPECT_THROW(CheckOutputs(out, 96, 72), ConfigError);
  out.frames_dir = file;
  EXPECT_THROW(CheckOutputs(out, 96, 72), ConfigError);
  out.frames_dir = tmp.path() + "/frames";
  out.fps = 0;
  EXPECT_THROW(CheckOutputs(out, 96, 72), ConfigError);
  out.fps = 30;
  EXPECT_NO_THROW(CheckOutputs(out, 95, 71)) << "PNG frames accept odd sizes";
  out.video.ffmpeg = "epinet-no-such-ffmpeg";
  out.video_path = tmp.path() + "/v.mp4";
  try {
    CheckOutputs(out, 96, 72);
    ADD_FAILURE() << "missing ffmpeg accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("ffmpeg not found"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(tmp.path())) << "checks must not create anything";
}

TEST(render, PngRoundTrip) {
  TempDir tmp;
  Image img(7, 5);
  for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = static_cast<std::uint8_t>(i * 37);
  for (int level : {0, 1, 9}) {
    const std::string p = tmp.path() + "/x" + std::to_string(level) + ".png";
    WritePng(p, img, level);
    const Image back = ReadPng(p);
    EXPECT_EQ(back.width, 7);
    EXPECT_EQ(back.height, 5);
    EXPECT_EQ(back.rgb, img.rgb);
  }
  EXPECT_THROW(ReadPng(tmp.path() + "/missing.png"), std::runtime_error);
  EXPECT_THROW(WritePng("/proc/nope/x.png", img), std::runtime_error);
}

TEST(render, Mp4HasTheExpectedFrameCountAndSize) {
  if (FindExecutable("ffmpeg").empty() || FindExecutable("ffprobe").empty()) GTEST_SKIP() << "no ffmpeg/ffprobe";
  ModelPtr m = LoadFixture("render_pointmass.xml");
  ASSERT_TRUE(m);
  const std::vector<RecordedEpisode> eps = {Simulate(m.get(), false, 0.5, 20.0),
                                            Simulate(m.get(), false, 0.3, 20.0)};
  EpisodeRenderer r(m.get(), testing::ViewOf("pointmass", m.get()), Small(96, 72));
  r.FrameEpisodes(eps);
  TempDir tmp;
  OutputSettings out;
  out.video_path = tmp.path() + "/sub/v.mp4";
  out.fps = 20.0;
  out.title_cards = true;
  out.title_card_s = 0.25;  // 5 frames each
  CheckOutputs(out, 96, 72);
  const RenderStats st = RenderEpisodes(r, eps, out, {{"episode 0", "first"}, {"episode 1", "second"}});
  const long long expected = 5 + 11 + 5 + 7;
  EXPECT_EQ(st.frames, expected);
  EXPECT_EQ(st.card_frames, 10);
  ASSERT_TRUE(fs::exists(out.video_path));
  const std::string probe =
      testing_support::Run({"ffprobe", "-v", "error", "-select_streams", "v:0", "-count_frames", "-show_entries",
                            "stream=nb_read_frames,width,height,pix_fmt,codec_name", "-of",
                            "default=noprint_wrappers=1", out.video_path})
          .out;
  EXPECT_NE(probe.find("width=96"), std::string::npos) << probe;
  EXPECT_NE(probe.find("height=72"), std::string::npos) << probe;
  EXPECT_NE(probe.find("codec_name=h264"), std::string::npos) << probe;
  EXPECT_NE(probe.find("pix_fmt=yuv420p"), std::string::npos) << probe;
  EXPECT_NE(probe.find("nb_read_frames=" + std::to_string(expected)), std::string::npos) << probe;
  // No temporary files are left beside the video.
  int files = 0;
  for (const auto& e : fs::directory_iterator(tmp.path() + "/sub")) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(render, VideoWriterReportsAMissingFfmpegClearly) {
  TempDir tmp;
  VideoOptions opt;
  opt.ffmpeg = "epinet-no-such-ffmpeg";
  try {
    VideoWriter w(tmp.path() + "/v.mp4", 96, 72, 30, opt);
    ADD_FAILURE() << "started without ffmpeg";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ffmpeg not found"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("PNG"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(tmp.path()));
}

}  // namespace
}  // namespace epinet::render
