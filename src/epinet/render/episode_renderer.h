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

#include "epinet/render/gl_context.h"
#include "epinet/render/image.h"
#include "epinet/core/kinds.h"
#include "epinet/core/recording.h"

namespace epinet::render {

using epinet::PlantKind;

struct RenderSettings {
  int width = 640;
  int height = 480;
  // "auto": a fixed free camera framing the recorded motion (side view for the cart-pole,
  // top view for the point mass); "free": MuJoCo's default free camera; otherwise the name of
  // a camera in the model.
  std::string camera = "auto";
  bool shadows = false;
  bool reflections = false;
  bool skybox = true;  // the model's skybox, if any (off: black background, ~2x faster side views)
  int multisamples = 0;
  bool overlays = true;
  Eigen::Vector2d target{1.0, 0.0};  // point mass: target p_T in slide-joint coordinates
  double target_tolerance = 0.05;    // point mass: radius of the task's tolerance disc (the task's bound)
  // Generic MJCF plant: the mapped joints (qpos address, name, hinge or slide) and their
  // operating pose, for the overlay of each joint's deviation.
  std::vector<int> mapped_qpos_adr;
  std::vector<std::string> mapped_names;
  std::vector<char> mapped_is_hinge;
  Eigen::VectorXd mapped_origin;
};

// Limits of the frame size (llvmpipe's renderbuffer limit is far above this).
constexpr int kMaxFrameSize = 8192;

class EpisodeRenderer {
 public:
  // Copies `model` (the caller keeps its own) and sets its offscreen buffer to the frame size.
  // @throws ConfigError for a zero/negative/oversized frame, an unknown camera (the message
  // lists the model's cameras) or a model without the plant's joints (cart-pole: a slide and a
  // hinge; point mass: two slides); std::runtime_error if the GL context cannot be made.
  EpisodeRenderer(const mjModel* model, PlantKind kind, const RenderSettings& settings);
  ~EpisodeRenderer();
  EpisodeRenderer(const EpisodeRenderer&) = delete;
  EpisodeRenderer& operator=(const EpisodeRenderer&) = delete;

  // Fixes the "auto" camera so that every frame of `episodes` is in view (one camera for all,
  // so episodes rendered back to back are comparable). Without a call the camera frames the
  // model's initial configuration.
  void FrameEpisodes(const std::vector<RecordedEpisode>& episodes);

  // Frame `i` of `ep` with overlays (time, k, task quantity, network bars; point-mass target
  // and path so far). `x_scale` > 0 is the bar scale (EpisodeXScale). The image is owned by the
  // renderer and valid until the next call.  @throws std::invalid_argument if the frame's
  // qpos size is not the model's nq.
  const Image& RenderFrame(const RecordedEpisode& ep, size_t i, double x_scale);
  // The scene alone at configuration `qpos`: mjr_render + mjr_readPixels, no overlays or
  // decorations (the benchmark's "raw" rate; rows still flipped).
  const Image& RenderScene(const Eigen::VectorXd& qpos);
  // A full-frame title card.
  const Image& RenderTitleCard(const std::string& title, const std::string& subtitle);

  // The task quantity at configuration `qpos`: the pole angle θ in degrees (cart-pole) or the
  // distance |p − p_T| to the target (point mass).
  double TaskQuantity(const Eigen::VectorXd& qpos);

  const RenderSettings& settings() const { return settings_; }
  const mjModel* model() const { return m_; }

 private:
  void SetConfiguration(const Eigen::VectorXd& qpos);
  void UpdateScene();
  void AddPointMassDecor(const RecordedEpisode& ep, size_t i);
  void DrawOverlays(const RecordedEpisode& ep, size_t i, double x_scale);
  void ReadPixels();
  Eigen::Vector3d BodyPosition(const Eigen::VectorXd& qpos);

  PlantKind kind_;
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
  // Plant mapping: cart-pole slide/hinge qpos addresses; point mass: the two slides and the
  // body they move.
  int slide_adr_ = -1, hinge_adr_ = -1, slide2_adr_ = -1, body_ = -1;
  Eigen::Vector3d target_world_ = Eigen::Vector3d::Zero();
  double body_radius_ = 0.0;  // largest rbound of the point-mass body's geoms
  // Point-mass path of the episode last rendered (world positions of every frame).
  const RecordedEpisode* path_episode_ = nullptr;
  size_t path_frames_ = 0;
  std::vector<Eigen::Vector3d> path_;
  std::vector<size_t> path_keep_;  // indices of the thinned path
  // Plant mjcf: moving bodies with mass but no geom the scene draws, shown as their
  // equivalent-inertia boxes (half sizes per body), as MuJoCo's inertia visualisation does.
  std::vector<int> unseen_bodies_;
  std::vector<Eigen::Vector3d> unseen_half_;
  void AddInertiaBoxes();
};

// max_t max_i |x_i(t)| over the episode, or 1 if the network never moves.
double EpisodeXScale(const RecordedEpisode& ep);

}  // namespace epinet::render
