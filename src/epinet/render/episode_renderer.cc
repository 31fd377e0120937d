#include "epinet/render/episode_renderer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "epinet/core/error.h"
#include "epinet/core/format.h"
#include "epinet/render/overlay.h"

namespace epinet::render {
namespace {

constexpr int kMaxPathSegments = 200;

int FontScaleFor(int height) {
  if (height < 300) return mjFONTSCALE_50;
  if (height < 650) return mjFONTSCALE_100;
  if (height < 950) return mjFONTSCALE_150;
  return mjFONTSCALE_200;
}

std::string CameraList(const mjModel* m) {
  std::string s = "auto, free";
  for (int i = 0; i < m->ncam; ++i) {
    const char* name = mj_id2name(m, mjOBJ_CAMERA, i);
    if (name && *name) s += std::string(", ") + name;
  }
  return s;
}

// A geom the default scene options draw: groups 0–2 and not fully transparent.
bool GeomVisible(const mjModel* m, int g) {
  if (m->geom_group[g] < 0 || m->geom_group[g] > 2) return false;
  const int mat = m->geom_matid[g];
  const float alpha = mat >= 0 ? m->mat_rgba[4 * mat + 3] : m->geom_rgba[4 * g + 3];
  return alpha > 0.0f;
}

}  // namespace


EpisodeRenderer::EpisodeRenderer(const mjModel* model, const PlantView& view, const RenderSettings& s)
    : view_(view), settings_(s) {
  if (!model) throw std::invalid_argument("EpisodeRenderer: null model");
  if (s.width < 1 || s.height < 1 || s.width > kMaxFrameSize || s.height > kMaxFrameSize)
    throw ConfigError("frame size must lie in [1, " + std::to_string(kMaxFrameSize) + "] pixels per side, got " +
                      std::to_string(s.width) + "x" + std::to_string(s.height));
  if (s.multisamples < 0 || s.multisamples > 16)
    throw ConfigError("multisamples must lie in [0, 16], got " + std::to_string(s.multisamples));

  // The view's addresses, checked before any GL work.
  auto check_adr = [&](const std::vector<int>& adr) {
    for (int a : adr)
      if (a < 0 || a >= model->nq) throw std::invalid_argument("EpisodeRenderer: qpos address out of range");
  };
  for (const PlantView::Readout& r : view.readouts) {
    check_adr(r.qpos_adr);
    if (!r.origin.empty() && r.origin.size() != r.qpos_adr.size())
      throw std::invalid_argument("EpisodeRenderer: a readout's origin does not match its addresses");
    if (r.kind == PlantView::Readout::Kind::kTargetDistance && !view.target)
      throw std::invalid_argument("EpisodeRenderer: a target-distance readout needs a target");
  }
  if (view.target) {
    check_adr(view.target->qpos_adr);
    if (view.target->value.size() != view.target->qpos_adr.size() || view.target->joint < 0 ||
        view.target->joint >= model->njnt)
      throw std::invalid_argument("EpisodeRenderer: inconsistent target");
    body_ = model->jnt_bodyid[view.target->joint];
  }

  // Camera, checked before any GL work.
  int camid = -1;
  if (s.camera != "auto" && s.camera != "free") {
    camid = mj_name2id(model, mjOBJ_CAMERA, s.camera.c_str());
    if (camid < 0) throw ConfigError("unknown camera \"" + s.camera + "\" (this model has: " + CameraList(model) + ")");
  }

  m_ = mj_copyModel(nullptr, model);
  if (!m_) throw std::runtime_error("cannot copy the MuJoCo model");
  m_->vis.global.offwidth = s.width;
  m_->vis.global.offheight = s.height;
  m_->vis.quality.offsamples = s.multisamples;
  d_ = mj_makeData(m_);
  // A target the view draws itself (at the body's height); the model's own marker site for it
  // would duplicate it.
  if (!view.hidden_site.empty()) {
    const int site = mj_name2id(m_, mjOBJ_SITE, view.hidden_site.c_str());
    if (site >= 0) m_->site_rgba[4 * site + 3] = 0.0f;
  }

  if (view.light_and_show_unseen) {
    // A user's model need not bring lights or geoms (docs/method.md §9, Rendering): without a
    // light of its own it is lit by the headlight, raised to dm_control's levels; a moving body
    // with mass but no drawn geom is shown as its equivalent-inertia box.
    if (m_->nlight == 0) {
      m_->vis.headlight.active = 1;
      for (int k = 0; k < 3; ++k) {
        m_->vis.headlight.ambient[k] = std::max(m_->vis.headlight.ambient[k], 0.4f);
        m_->vis.headlight.diffuse[k] = std::max(m_->vis.headlight.diffuse[k], 0.8f);
      }
    }
    std::vector<char> seen(m_->nbody, 0);
    for (int g = 0; g < m_->ngeom; ++g)
      if (GeomVisible(m_, g)) seen[m_->geom_bodyid[g]] = 1;
    for (int b = 1; b < m_->nbody; ++b) {
      if (seen[b] || m_->body_weldid[b] == 0 || !(m_->body_mass[b] > 0)) continue;
      const mjtNum* I = m_->body_inertia + 3 * b;
      const double mass = m_->body_mass[b];
      Eigen::Vector3d half;
      for (int k = 0; k < 3; ++k)
        half(k) = 0.5 * std::sqrt(std::max(0.0, 6.0 * (I[(k + 1) % 3] + I[(k + 2) % 3] - I[k]) / mass));
      half = half.cwiseMax(0.01);  // a point mass still shows
      unseen_bodies_.push_back(b);
      unseen_half_.push_back(half);
    }
  }

  mjv_defaultOption(&opt_);
  mjv_defaultScene(&scn_);
  mjv_makeScene(m_, &scn_, m_->ngeom + m_->nbody + kMaxPathSegments + 64);
  scn_.flags[mjRND_SHADOW] = s.shadows ? 1 : 0;
  scn_.flags[mjRND_REFLECTION] = s.reflections ? 1 : 0;
  scn_.flags[mjRND_SKYBOX] = s.skybox ? 1 : 0;

  mjv_defaultCamera(&cam_);
  if (camid >= 0) {
    cam_.type = mjCAMERA_FIXED;
    cam_.fixedcamid = camid;
  } else {
    mjv_defaultFreeCamera(m_, &cam_);
  }

  mjr_defaultContext(&con_);
  mjr_makeContext(m_, &con_, FontScaleFor(s.height));
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  if (con_.currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(&con_);
    mjv_freeScene(&scn_);
    mj_deleteData(d_);
    mj_deleteModel(m_);
    throw std::runtime_error("offscreen rendering is not supported by this OpenGL implementation");
  }
  viewport_ = {0, 0, s.width, s.height};
  readback_.resize(static_cast<size_t>(s.width) * s.height * 3);
  image_ = Image(s.width, s.height);

  // World position of the target and size of the moving body.
  mj_resetData(m_, d_);
  mj_forward(m_, d_);
  if (view.target) {
    Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(m_->qpos0, m_->nq);
    for (size_t k = 0; k < view.target->qpos_adr.size(); ++k) q(view.target->qpos_adr[k]) = view.target->value[k];
    target_world_ = BodyPosition(q);
    for (int g = 0; g < m_->ngeom; ++g)
      if (m_->geom_bodyid[g] == body_) body_radius_ = std::max(body_radius_, double(m_->geom_rbound[g]));
    if (!(body_radius_ > 0)) body_radius_ = 0.05;
  }
  if (s.camera == "auto") FrameEpisodes({});
}

EpisodeRenderer::~EpisodeRenderer() {
  gl_.MakeCurrent();
  mjr_freeContext(&con_);
  mjv_freeScene(&scn_);
  mj_deleteData(d_);
  mj_deleteModel(m_);
}

void EpisodeRenderer::SetConfiguration(const Eigen::VectorXd& qpos) {
  if (qpos.size() != m_->nq)
    throw std::invalid_argument("recorded qpos has " + std::to_string(qpos.size()) + " entries, the model has nq = " +
                                std::to_string(m_->nq));
  mju_copy(d_->qpos, qpos.data(), m_->nq);
  mju_zero(d_->qvel, m_->nv);
  mj_forward(m_, d_);
}

Eigen::Vector3d EpisodeRenderer::BodyPosition(const Eigen::VectorXd& qpos) {
  mju_copy(d_->qpos, qpos.data(), m_->nq);
  mj_kinematics(m_, d_);
  return Eigen::Vector3d(d_->xpos[3 * body_], d_->xpos[3 * body_ + 1], d_->xpos[3 * body_ + 2]);
}

void EpisodeRenderer::FrameEpisodes(const std::vector<RecordedEpisode>& episodes) {
  if (settings_.camera != "auto") return;
  // Bounding box of the moving geoms (world body and planes excluded) over the episodes.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  auto extend = [&](const Eigen::VectorXd& q) {
    mju_copy(d_->qpos, q.data(), m_->nq);
    mj_kinematics(m_, d_);
    for (int g = 0; g < m_->ngeom; ++g) {
      if (m_->geom_bodyid[g] == 0 || m_->geom_type[g] == mjGEOM_PLANE) continue;
      const Eigen::Vector3d p(d_->geom_xpos[3 * g], d_->geom_xpos[3 * g + 1], d_->geom_xpos[3 * g + 2]);
      const double r = m_->geom_rbound[g];
      lo = lo.cwiseMin((p.array() - r).matrix());
      hi = hi.cwiseMax((p.array() + r).matrix());
    }
    for (size_t u = 0; u < unseen_bodies_.size(); ++u) {
      const int b = unseen_bodies_[u];
      const Eigen::Vector3d p(d_->xipos[3 * b], d_->xipos[3 * b + 1], d_->xipos[3 * b + 2]);
      const double r = unseen_half_[u].norm();
      lo = lo.cwiseMin((p.array() - r).matrix());
      hi = hi.cwiseMax((p.array() + r).matrix());
    }
  };
  extend(Eigen::Map<const Eigen::VectorXd>(m_->qpos0, m_->nq));
  for (const RecordedEpisode& ep : episodes) {
    const size_t stride = std::max<size_t>(1, ep.frames.size() / 300);
    for (size_t i = 0; i < ep.frames.size(); i += stride)
      if (ep.frames[i].qpos.size() == m_->nq && ep.frames[i].qpos.allFinite()) extend(ep.frames[i].qpos);
    if (!ep.frames.empty() && ep.frames.back().qpos.size() == m_->nq && ep.frames.back().qpos.allFinite())
      extend(ep.frames.back().qpos);
  }
  if (view_.target) {
    lo = lo.cwiseMin((target_world_.array() - body_radius_).matrix());
    hi = hi.cwiseMax((target_world_.array() + body_radius_).matrix());
  }
  if (!(lo.array() <= hi.array()).all()) lo = hi = Eigen::Vector3d::Zero();

  const Eigen::Vector3d center = 0.5 * (lo + hi);
  // At least the view's half-extent each way, or (0) twice the largest moving part, so a small
  // body that moves little (a 1 cm ball) still fills the view.
  double floor = view_.min_half_extent;
  if (!(floor > 0)) {
    floor = 0.0;
    for (int g = 0; g < m_->ngeom; ++g)
      if (m_->body_weldid[m_->geom_bodyid[g]] != 0 && m_->geom_type[g] != mjGEOM_PLANE) floor = std::max(floor, 2.0 * m_->geom_rbound[g]);
    for (const Eigen::Vector3d& h : unseen_half_) floor = std::max(floor, 2.0 * h.norm());
    if (!(floor > 0)) floor = 0.25;
  }
  const Eigen::Vector3d half = (0.5 * (hi - lo)).cwiseMax(floor);
  const double tan_half = std::tan(0.5 * m_->vis.global.fovy * M_PI / 180.0);
  const double aspect = double(settings_.width) / settings_.height;
  // Side view along +y (x to the right, z up) or top view (x right, y up); kAuto: the side view
  // unless the moving parts spread more in y than in z (a planar arm or mass moving in the
  // horizontal plane).
  const bool side = view_.framing == PlantView::Framing::kSide ||
                    (view_.framing == PlantView::Framing::kAuto && (hi - lo)(1) <= (hi - lo)(2));
  const double h_half = half(0), v_half = side ? half(2) : half(1), depth = side ? half(1) : half(2);
  // Leave room for the overlays: the network bars take the bottom ~22 % of the frame, the info
  // block the top ~18 %.
  const double v_fill = 0.58, h_fill = 0.85;
  const double dist = std::max(h_half / (tan_half * aspect * h_fill), v_half / (tan_half * v_fill)) + depth;
  cam_.type = mjCAMERA_FREE;
  cam_.azimuth = 90.0;
  cam_.elevation = side ? -8.0 : -90.0;
  cam_.distance = dist;
  // Shift the view down by a little so the scene sits above the bars panel.
  const double shift = 0.06 * 2.0 * (dist - depth) * tan_half;
  for (int k = 0; k < 3; ++k) cam_.lookat[k] = center(k);
  if (side)
    cam_.lookat[2] -= shift;
  else
    cam_.lookat[1] -= shift;
}

void EpisodeRenderer::UpdateScene() {
  mjv_updateScene(m_, d_, &opt_, nullptr, &cam_, mjCAT_ALL, &scn_);
  if (!unseen_bodies_.empty()) AddInertiaBoxes();
}

void EpisodeRenderer::AddInertiaBoxes() {
  static const float rgba[4] = {0.85f, 0.55f, 0.25f, 1.0f};
  for (size_t u = 0; u < unseen_bodies_.size() && scn_.ngeom < scn_.maxgeom; ++u) {
    const int b = unseen_bodies_[u];
    const mjtNum size[3] = {unseen_half_[u](0), unseen_half_[u](1), unseen_half_[u](2)};
    mjvGeom* g = &scn_.geoms[scn_.ngeom++];
    mjv_initGeom(g, mjGEOM_BOX, size, d_->xipos + 3 * b, d_->ximat + 9 * b, rgba);
    g->category = mjCAT_DYNAMIC;
    g->objtype = mjOBJ_BODY;
    g->objid = b;
  }
}

void EpisodeRenderer::AddTargetDecor(const RecordedEpisode& ep, size_t i) {
  auto add = [&]() -> mjvGeom* {
    if (scn_.ngeom >= scn_.maxgeom) return nullptr;
    return &scn_.geoms[scn_.ngeom++];
  };
  // Target and its tolerance disc (the task check, e.g. docs/method.md §3).
  const double tol = std::max(view_.target->tolerance, 1e-3);
  // Decorations lie just under the body's centre plane, so the body is drawn over them.
  const double dz = -0.9 * body_radius_;
  const mjtNum pos[3] = {target_world_(0), target_world_(1), target_world_(2) + dz};
  const mjtNum disc_size[3] = {tol, tol, 0.002};
  const mjtNum mark_size[3] = {0.35 * body_radius_, 0.35 * body_radius_, 0.35 * body_radius_};
  const float disc_rgba[4] = {0.2f, 0.9f, 0.35f, 0.35f};
  const float mark_rgba[4] = {0.2f, 0.9f, 0.35f, 1.0f};
  if (mjvGeom* g = add()) {
    mjv_initGeom(g, mjGEOM_CYLINDER, disc_size, pos, nullptr, disc_rgba);
    g->category = mjCAT_DECOR;
  }
  if (mjvGeom* g = add()) {
    mjv_initGeom(g, mjGEOM_SPHERE, mark_size, pos, nullptr, mark_rgba);
    g->category = mjCAT_DECOR;
  }

  // Path so far: world positions of the episode's frames, computed once per episode and
  // thinned to points at least half a body radius apart (a resting mass adds no segments).
  if (path_episode_ != &ep || path_frames_ != ep.frames.size()) {
    path_.clear();
    path_keep_.clear();
    for (size_t j = 0; j < ep.frames.size(); ++j) {
      path_.push_back(ep.frames[j].qpos.size() == m_->nq ? BodyPosition(ep.frames[j].qpos) : Eigen::Vector3d::Zero());
      if (path_keep_.empty() || (path_[j] - path_[path_keep_.back()]).norm() >= 0.5 * body_radius_)
        path_keep_.push_back(j);
    }
    path_episode_ = &ep;
    path_frames_ = ep.frames.size();
    mju_copy(d_->qpos, ep.frames[i].qpos.data(), m_->nq);
    mj_kinematics(m_, d_);
  }
  const size_t kept = static_cast<size_t>(
      std::upper_bound(path_keep_.begin(), path_keep_.end(), i) - path_keep_.begin());  // kept points ≤ i
  const size_t stride = std::max<size_t>(1, (kept + kMaxPathSegments - 1) / kMaxPathSegments);
  const float path_rgba[4] = {1.0f, 0.85f, 0.2f, 1.0f};
  auto segment = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    mjvGeom* g = add();
    if (!g) return;
    mjv_initGeom(g, mjGEOM_NONE, nullptr, nullptr, nullptr, path_rgba);
    mjv_makeConnector(g, mjGEOM_LINE, 3.0, a(0), a(1), a(2) + dz, b(0), b(1), b(2) + dz);
    g->category = mjCAT_DECOR;
  };
  size_t prev = 0;  // index into path_
  for (size_t q = stride; q < kept; q += stride) {
    segment(path_[prev], path_[path_keep_[q]]);
    prev = path_keep_[q];
  }
  if (prev != i) segment(path_[prev], path_[i]);
}

void EpisodeRenderer::DrawOverlays(const RecordedEpisode& ep, size_t i, double x_scale) {
  const RecordedFrame& f = ep.frames[i];
  InfoLines info;
  info.Add("time", Format("%.2f s", f.time));
  if (settings_.height < kCompactOverlayHeight) {  // small frames: the time and unlabelled bars only
    DrawInfo(con_, viewport_, info);
    if (f.x.size() > 0) DrawNetworkBars(con_, viewport_, f.x, ep.lesion, x_scale, true);
    return;
  }
  if (ep.k >= 0) info.Add("episode", "k = " + std::to_string(ep.k));
  for (const PlantView::Readout& r : view_.readouts) {
    std::string text;
    switch (r.kind) {
      case PlantView::Readout::Kind::kText:
        text = r.format;
        break;
      case PlantView::Readout::Kind::kTargetDistance:
        text = Format(r.format.c_str(), (BodyPosition(f.qpos) - target_world_).norm());
        break;
      case PlantView::Readout::Kind::kValues: {
        double v[2] = {0.0, 0.0};
        for (size_t k = 0; k < r.qpos_adr.size() && k < 2; ++k)
          v[k] = (f.qpos(r.qpos_adr[k]) - (r.origin.empty() ? 0.0 : r.origin[k])) * r.scale;
        text = r.qpos_adr.size() == 1 ? Format(r.format.c_str(), v[0]) : Format(r.format.c_str(), v[0], v[1]);
        break;
      }
    }
    info.Add(r.label, text);
  }
  DrawInfo(con_, viewport_, info);
  std::string caption = ep.title;
  if (!ep.lesion.empty()) {
    std::string units;
    for (size_t j = 0; j < ep.lesion.size(); ++j) units += (j ? "," : "") + std::to_string(ep.lesion[j]);
    caption += (caption.empty() ? "" : "\n") + std::string("lesioned units ") + units;
  }
  DrawCaption(con_, viewport_, caption);
  if (f.x.size() > 0) DrawNetworkBars(con_, viewport_, f.x, ep.lesion, x_scale);
}

void EpisodeRenderer::ReadPixels() {
  mjr_readPixels(readback_.data(), nullptr, viewport_, &con_);
  const size_t row = static_cast<size_t>(settings_.width) * 3;
  for (int y = 0; y < settings_.height; ++y)
    std::copy_n(readback_.data() + (settings_.height - 1 - y) * row, row, image_.row(y));
}

const Image& EpisodeRenderer::RenderFrame(const RecordedEpisode& ep, size_t i, double x_scale) {
  if (i >= ep.frames.size()) throw std::out_of_range("frame index beyond the episode");
  gl_.MakeCurrent();
  SetConfiguration(ep.frames[i].qpos);
  UpdateScene();
  if (view_.target && settings_.overlays) AddTargetDecor(ep, i);
  mjr_render(viewport_, &scn_, &con_);
  if (settings_.overlays) DrawOverlays(ep, i, x_scale);
  ReadPixels();
  return image_;
}

const Image& EpisodeRenderer::RenderScene(const Eigen::VectorXd& qpos) {
  gl_.MakeCurrent();
  SetConfiguration(qpos);
  UpdateScene();
  mjr_render(viewport_, &scn_, &con_);
  ReadPixels();
  return image_;
}

const Image& EpisodeRenderer::RenderTitleCard(const std::string& title, const std::string& subtitle) {
  gl_.MakeCurrent();
  DrawTitleCard(con_, viewport_, title, subtitle);
  ReadPixels();
  return image_;
}

double EpisodeXScale(const RecordedEpisode& ep) {
  double s = 0.0;
  for (const RecordedFrame& f : ep.frames)
    if (f.x.size() && f.x.allFinite()) s = std::max(s, f.x.cwiseAbs().maxCoeff());
  return s > 0 ? s : 1.0;
}

}  // namespace epinet::render
