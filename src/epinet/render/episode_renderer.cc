#include "epinet/render/episode_renderer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "epinet/core/error.h"
#include "epinet/render/overlay.h"

namespace epinet::render {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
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

// Joints of type `type` in model order, as qpos addresses.
std::vector<int> JointsOfType(const mjModel* m, int type, std::vector<int>* ids = nullptr) {
  std::vector<int> adr;
  for (int j = 0; j < m->njnt; ++j)
    if (m->jnt_type[j] == type) {
      adr.push_back(m->jnt_qposadr[j]);
      if (ids) ids->push_back(j);
    }
  return adr;
}

// A geom the default scene options draw: groups 0–2 and not fully transparent.
bool GeomVisible(const mjModel* m, int g) {
  if (m->geom_group[g] < 0 || m->geom_group[g] > 2) return false;
  const int mat = m->geom_matid[g];
  const float alpha = mat >= 0 ? m->mat_rgba[4 * mat + 3] : m->geom_rgba[4 * g + 3];
  return alpha > 0.0f;
}

}  // namespace


EpisodeRenderer::EpisodeRenderer(const mjModel* model, PlantKind kind, const RenderSettings& s)
    : kind_(kind), settings_(s) {
  if (!model) throw std::invalid_argument("EpisodeRenderer: null model");
  if (s.width < 1 || s.height < 1 || s.width > kMaxFrameSize || s.height > kMaxFrameSize)
    throw ConfigError("frame size must lie in [1, " + std::to_string(kMaxFrameSize) + "] pixels per side, got " +
                      std::to_string(s.width) + "x" + std::to_string(s.height));
  if (s.multisamples < 0 || s.multisamples > 16)
    throw ConfigError("multisamples must lie in [0, 16], got " + std::to_string(s.multisamples));

  // Plant mapping, checked before any GL work.
  std::vector<int> slide_ids;
  const std::vector<int> slides = JointsOfType(model, mjJNT_SLIDE, &slide_ids);
  const std::vector<int> hinges = JointsOfType(model, mjJNT_HINGE);
  if (kind == PlantKind::kMjcf) {
    // Generic model: nothing to look up; the overlays use settings.mapped_*.
    if (s.mapped_origin.size() != static_cast<Eigen::Index>(s.mapped_qpos_adr.size()) ||
        s.mapped_names.size() != s.mapped_qpos_adr.size() || s.mapped_is_hinge.size() != s.mapped_qpos_adr.size())
      throw std::invalid_argument("EpisodeRenderer: inconsistent mapped joints");
    for (int adr : s.mapped_qpos_adr)
      if (adr < 0 || adr >= model->nq) throw std::invalid_argument("EpisodeRenderer: qpos address out of range");
  } else if (kind == PlantKind::kCartPole) {
    if (slides.empty() || hinges.empty())
      throw ConfigError("a cart-pole model needs a slide joint (cart) and a hinge joint (pole)");
    slide_adr_ = slides[0];
    hinge_adr_ = hinges[0];
  } else {
    if (slides.size() < 2) throw ConfigError("a point-mass model needs two slide joints (x and y)");
    slide_adr_ = slides[0];
    slide2_adr_ = slides[1];
    body_ = model->jnt_bodyid[slide_ids[1]];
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
  // The point mass's target and tolerance are drawn by the renderer at the body's height; a
  // model's own marker site named "target" would duplicate it.
  if (kind == PlantKind::kPointMass) {
    const int site = mj_name2id(m_, mjOBJ_SITE, "target");
    if (site >= 0) m_->site_rgba[4 * site + 3] = 0.0f;
  }

  if (kind == PlantKind::kMjcf) {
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
  if (kind == PlantKind::kPointMass) {
    Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(m_->qpos0, m_->nq);
    q(slide_adr_) = s.target(0);
    q(slide2_adr_) = s.target(1);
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

double EpisodeRenderer::TaskQuantity(const Eigen::VectorXd& qpos) {
  if (qpos.size() != m_->nq) throw std::invalid_argument("qpos size is not the model's nq");
  if (kind_ == PlantKind::kCartPole) return qpos(hinge_adr_) * kRadToDeg;
  if (kind_ == PlantKind::kMjcf) {  // largest deviation of a mapped joint from its operating pose
    double d = 0.0;
    for (size_t j = 0; j < settings_.mapped_qpos_adr.size(); ++j)
      d = std::max(d, std::abs(qpos(settings_.mapped_qpos_adr[j]) - settings_.mapped_origin(j)));
    return d;
  }
  return (BodyPosition(qpos) - target_world_).norm();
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
  if (kind_ == PlantKind::kPointMass) {
    lo = lo.cwiseMin((target_world_.array() - body_radius_).matrix());
    hi = hi.cwiseMax((target_world_.array() + body_radius_).matrix());
  }
  if (!(lo.array() <= hi.array()).all()) lo = hi = Eigen::Vector3d::Zero();

  const Eigen::Vector3d center = 0.5 * (lo + hi);
  // The paper plants: at least 0.25 m each way. A generic model: at least twice its largest
  // moving part, so a small body that moves little (a 1 cm ball) still fills the view.
  double floor = 0.25;
  if (kind_ == PlantKind::kMjcf) {
    floor = 0.0;
    for (int g = 0; g < m_->ngeom; ++g)
      if (m_->body_weldid[m_->geom_bodyid[g]] != 0 && m_->geom_type[g] != mjGEOM_PLANE) floor = std::max(floor, 2.0 * m_->geom_rbound[g]);
    for (const Eigen::Vector3d& h : unseen_half_) floor = std::max(floor, 2.0 * h.norm());
    if (!(floor > 0)) floor = 0.25;
  }
  const Eigen::Vector3d half = (0.5 * (hi - lo)).cwiseMax(floor);
  const double tan_half = std::tan(0.5 * m_->vis.global.fovy * M_PI / 180.0);
  const double aspect = double(settings_.width) / settings_.height;
  // Cart-pole: side view along +y (x to the right, z up). Point mass: top view (x right, y up).
  // A generic model: the side view unless its moving parts spread more in y than in z (a
  // planar arm or mass moving in the horizontal plane).
  const bool side = kind_ == PlantKind::kCartPole || (kind_ == PlantKind::kMjcf && (hi - lo)(1) <= (hi - lo)(2));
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

void EpisodeRenderer::AddPointMassDecor(const RecordedEpisode& ep, size_t i) {
  auto add = [&]() -> mjvGeom* {
    if (scn_.ngeom >= scn_.maxgeom) return nullptr;
    return &scn_.geoms[scn_.ngeom++];
  };
  // Target and its tolerance disc (the task check, docs/method.md §3).
  const double tol = std::max(settings_.target_tolerance, 1e-3);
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
  if (ep.k >= 0) info.Add("episode", "k = " + std::to_string(ep.k));
  if (kind_ == PlantKind::kCartPole) {
    info.Add("theta", Format("%+.2f deg", f.qpos(hinge_adr_) * kRadToDeg));
    info.Add("cart", Format("%+.3f m", f.qpos(slide_adr_)));
  } else if (kind_ == PlantKind::kMjcf) {  // each mapped joint's deviation from the operating pose
    for (size_t j = 0; j < settings_.mapped_qpos_adr.size(); ++j) {
      const double dq = f.qpos(settings_.mapped_qpos_adr[j]) - settings_.mapped_origin(j);
      info.Add(settings_.mapped_names[j], settings_.mapped_is_hinge[j] ? Format("%+.3f deg", dq * kRadToDeg)
                                                                      : Format("%+.4f m", dq));
    }
  } else {
    info.Add("to target", Format("%.3f", (BodyPosition(f.qpos) - target_world_).norm()));
    info.Add("position", "(" + Format("%+.3f", f.qpos(slide_adr_)) + ", " + Format("%+.3f", f.qpos(slide2_adr_)) + ")");
    info.Add("target", "(" + Format("%+.3f", settings_.target(0)) + ", " + Format("%+.3f", settings_.target(1)) +
                           ")  green, 5 % disc");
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
  if (kind_ == PlantKind::kPointMass && settings_.overlays) AddPointMassDecor(ep, i);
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
