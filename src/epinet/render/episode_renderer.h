// Replays a RecordedEpisode through MuJoCo's offscreen renderer (docs/method.md §7): qpos →
// mj_forward → mjv_updateScene → mjr_render into an offscreen FBO of the frame size → overlays →
// mjr_readPixels, rows flipped top-down. Never drives the learner or the physics.
//
// Fast settings by default (OSMesa/llvmpipe): no multisampling, shadows and reflections off.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "epinet/core/plant_view.h"
#include "epinet/core/recording.h"
#include "epinet/render/gl_context.h"
#include "epinet/render/image.h"

namespace epinet::render {

struct RenderSettings {
  int width = 640;
  int height = 480;
  // "auto": a fixed free camera framing the recorded motion as the plant's view says (a side or
  // a top view); "free": MuJoCo's default free camera; otherwise the name of a camera in the
  // model.
  std::string camera = "auto";
  bool shadows = false;
  bool reflections = false;
  bool skybox = true;  // the model's skybox, if any (off: black background, ~2x faster side views)
  int multisamples = 0;
  bool overlays = true;
};

// Limits of the frame size (llvmpipe's renderbuffer limit is far above this).
constexpr int kMaxFrameSize = 8192;
// Frames less high than this get compact overlays (the time and unlabelled network bars: the
// smallest font would otherwise cover the scene).
constexpr int kCompactOverlayHeight = 200;

class EpisodeRenderer {
 public:
  // Copies `model` (the caller keeps its own) and sets its offscreen buffer to the frame size;
  // `view` is what the plant shows besides the scene (its spec's PlantSpec::View).
  // @throws ConfigError for a zero/negative/oversized frame or an unknown camera (the message
  // lists the model's cameras); std::invalid_argument for a view whose addresses are not the
  // model's; std::runtime_error if the GL context cannot be made.
  EpisodeRenderer(const mjModel* model, const PlantView& view, const RenderSettings& settings);
  ~EpisodeRenderer();
  EpisodeRenderer(const EpisodeRenderer&) = delete;
  EpisodeRenderer& operator=(const EpisodeRenderer&) = delete;

  // Fixes the "auto" camera so that every frame of `episodes` is in view (one camera for all,
  // so episodes rendered back to back are comparable). Without a call the camera frames the
  // model's initial configuration.
  void FrameEpisodes(const std::vector<RecordedEpisode>& episodes);

  // Frame `i` of `ep` with overlays (time, k, the view's readouts, network bars; the view's
  // target and the path so far). `x_scale` > 0 is the bar scale (EpisodeXScale). The image is owned by the
  // renderer and valid until the next call.  @throws std::invalid_argument if the frame's
  // qpos size is not the model's nq.
  const Image& RenderFrame(const RecordedEpisode& ep, size_t i, double x_scale);
  // The scene alone at configuration `qpos`: mjr_render + mjr_readPixels, no overlays or
  // decorations (the benchmark's "raw" rate; rows still flipped).
  const Image& RenderScene(const Eigen::VectorXd& qpos);
  // A full-frame title card.
  const Image& RenderTitleCard(const std::string& title, const std::string& subtitle);

  const RenderSettings& settings() const { return settings_; }
  const PlantView& view() const { return view_; }
  const mjModel* model() const { return m_; }

 private:
  void SetConfiguration(const Eigen::VectorXd& qpos);
  void UpdateScene();
  void AddTargetDecor(const RecordedEpisode& ep, size_t i);
  void DrawOverlays(const RecordedEpisode& ep, size_t i, double x_scale);
  void ReadPixels();
  Eigen::Vector3d BodyPosition(const Eigen::VectorXd& qpos);

  PlantView view_;
  RenderSettings settings_;
  GlContext gl_;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  mjvScene scn_;
  mjvCamera cam_;
  mjvOption opt_;
  mjrContext con_;
  mjrRect viewport_{0, 0, 0, 0};
  std::vector<unsigned char> readback_;  // bottom-up rows from mjr_readPixels
  Image image_;
  // The view's target: the body that should reach it, the target's world position and the
  // body's size (largest rbound of its geoms).
  int body_ = -1;
  Eigen::Vector3d target_world_ = Eigen::Vector3d::Zero();
  double body_radius_ = 0.0;
  // Path of the target's body in the episode last rendered (world positions of every frame).
  const RecordedEpisode* path_episode_ = nullptr;
  size_t path_frames_ = 0;
  std::vector<Eigen::Vector3d> path_;
  std::vector<size_t> path_keep_;  // indices of the thinned path
  // With PlantView::light_and_show_unseen: moving bodies with mass but no geom the scene draws,
  // shown as their equivalent-inertia boxes (half sizes per body), as MuJoCo's inertia
  // visualisation does.
  std::vector<int> unseen_bodies_;
  std::vector<Eigen::Vector3d> unseen_half_;
  void AddInertiaBoxes();
};

// max_t max_i |x_i(t)| over the episode, or 1 if the network never moves.
double EpisodeXScale(const RecordedEpisode& ep);

}  // namespace epinet::render
