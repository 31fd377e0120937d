#include "epinet/jobs/render_job.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "epinet/setup/settings.h"
#include "epinet/core/io.h"
#include "epinet/core/math.h"
#include "epinet/core/output_set.h"
#include "epinet/backends/mujoco_backend.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/mujoco/model.h"
#include "epinet/mujoco/plant.h"
#include "epinet/render/overlay.h"
#include "epinet/setup/problem.h"

namespace epinet::render {
namespace {

namespace fs = std::filesystem;

// Plant mjcf, default render start: the task's start scaled to these amplitudes (rad, m).
constexpr double kMjcfRenderHinge = 1.0 * kDeg;
constexpr double kMjcfRenderSlide = 0.01;

json ReadJson(const std::string& path) { return ReadJsonFile(path); }

Eigen::MatrixXd MatrixField(const json& j, const char* key, const std::string& path) {
  if (!j.contains(key)) throw ConfigError(path + " has no \"" + key + "\"");
  try {
    return MatrixFromJson(j[key]);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(path + " \"" + key + "\": " + e.what());
  }
}

double RelErr(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Ref) {
  return (X.allFinite() && Ref.norm() > 0) ? (X - Ref).norm() / Ref.norm() : INFINITY;
}

// The policy to render and the problem it belongs to.
struct Source {
  Problem problem;
  Eigen::MatrixXd W;
  std::vector<IterationRecord> history;  // learning episodes (when learned here)
  bool diverged = false;                 // learning ended in an episode that has no record
  int lesion_episode = -1;               // first lesioned learning episode, or -1
  Eigen::MatrixXd W_star;
  std::string description;
};

// One noise-free episode u = W Ω on the MuJoCo plant from Ω0, frames at `fps` of simulated
// time; a cart-pole whose |θ| passes 90° is followed for one more second, then cut.
RecordedEpisode RunEpisode(MujocoPlant& plant, const Eigen::MatrixXd& W, const Eigen::VectorXd& Omega0, int T,
                           double fps, RecordedEpisode header, bool cartpole, bool* fell) {
  EpisodeRecorder rec(fps, std::move(header));
  plant.Reset(Omega0);
  rec.Start(plant);
  plant.SetSubstepObserver(rec.Observer());
  Eigen::VectorXd Omega = Omega0, u;
  int after_fall = -1;
  const int grace = static_cast<int>(std::lround(1.0 / plant.dt()));
  *fell = false;
  for (int t = 0; t < T; ++t) {
    u.noalias() = W * Omega;
    Omega = plant.Step(u);
    if (!Omega.allFinite()) {
      *fell = true;
      break;
    }
    if (cartpole && after_fall < 0 && std::abs(Omega(1)) > 90.0 * kDeg) {
      *fell = true;
      after_fall = 0;
    }
    if (after_fall >= 0 && ++after_fall > grace) break;
  }
  plant.SetSubstepObserver({});
  return rec.Take();
}

Settings LearningSettings(const RenderJobSettings& job) {
  Config s;
  if (!job.config.empty()) s = ConfigFromFile(job.config, s);
  s.plant = ParsePlantKind(job.plant);
  if (job.seed) s.seed = *job.seed;
  if (s.backend != BackendKind::kLinear)
    throw ConfigError(std::string("epinet render learns on the linear model; to render a policy learned on the \"") +
                      ToString(s.backend) + "\" backend, run epinet learn --backend " + ToString(s.backend) +
                      " and pass --policy");
  s.lesion.reset();
  if (!job.lesion.empty() && job.lesion_at != "render") {
    LesionSchedule ls;
    ls.units = job.lesion;
    if (job.lesion_at == "converged") {
      ls.after_convergence = true;
    } else {
      try {
        size_t pos = 0;
        ls.at_episode = std::stoi(job.lesion_at, &pos);
        if (pos != job.lesion_at.size() || ls.at_episode < 0) throw std::invalid_argument("");
      } catch (const std::exception&) {
        throw ConfigError("--lesion-at must be render, converged or an episode index, got \"" + job.lesion_at + "\"");
      }
    }
    s.lesion = ls;
  }
  return Resolve(s);
}

Source LoadPolicy(const RenderJobSettings& job) {
  if (job.lesion_at != "render")
    throw ConfigError("--lesion-at " + job.lesion_at + " needs learning; with --policy the lesion is applied to "
                      "the rendered episodes only (--lesion-at render)");
  if (job.learning) throw ConfigError("--episodes learning renders a learning run: leave out --policy");
  const fs::path result(job.policy);
  const fs::path dir = result.has_parent_path() ? result.parent_path() : fs::path(".");
  const json res = ReadJson(job.policy);
  Source src;
  src.W = MatrixField(res, "W", job.policy);
  Config c;
  const fs::path cfg = dir / "config.json";
  // The policy's own settings give n, the seed and so b: without them the readout would be
  // rebuilt from defaults and the rendered network would not be the one that learned W.
  if (!fs::exists(cfg))
    throw ConfigError("--policy " + job.policy + ": no config.json beside it (the settings that give n and b)");
  c = ConfigFromFile(cfg.string(), c);
  if (c.plant != ParsePlantKind(job.plant))
    throw ConfigError(job.policy + " is a " + ToString(c.plant) + " policy, not " + job.plant);
  if (c.plant != PlantKind::kMjcf) c.backend = BackendKind::kLinear;  // only b and the shapes are needed here
  c.lesion.reset();
  c.W0 = InitialPolicy::kZero;  // the policy is W; W0 is not needed
  if (c.plant == PlantKind::kMjcf && !job.model.empty()) c.model = job.model;
  const Settings s = ResolveSettings(c);
  Rng rng(s.seed);
  src.problem = BuildProblem(s, rng);
  const fs::path prob = dir / "problem.json";
  if (fs::exists(prob)) {
    const Eigen::MatrixXd b = MatrixField(ReadJson(prob.string()), "b", prob.string());
    if (b.rows() != src.problem.b.rows() || b.cols() != src.problem.b.cols())
      throw ConfigError(prob.string() + ": b has the wrong shape");
    src.problem.b = b;
  }
  if (src.W.rows() != s.n || src.W.cols() != s.state_dim())
    throw ConfigError(job.policy + ": W is " + std::to_string(src.W.rows()) + "x" + std::to_string(src.W.cols()) +
                      ", expected n x n' = " + std::to_string(s.n) + "x" + std::to_string(s.state_dim()));
  if (res.contains("W_star")) src.W_star = MatrixField(res, "W_star", job.policy);
  src.description = "policy from " + job.policy;
  return src;
}

Source LearnPolicy(const Settings& s) {
  LearnReport rep = RunLearn(s);
  Source src;
  src.problem = rep.problem;
  src.W = rep.learn.W;
  src.history = rep.learn.history;
  src.diverged = rep.learn.status == LearnStatus::kDiverged &&
                 static_cast<size_t>(rep.learn.iterations) > rep.learn.history.size();
  src.lesion_episode = rep.learn.lesion_episode;
  src.W_star = rep.W_star;
  std::ostringstream d;
  d << "learned on the linear model (" << rep.learn.iterations << " episodes, " << ToString(rep.learn.status)
    << ", |W-W*|/|W*| = " << Format("%.1e", rep.W_rel_err) << ")";
  src.description = d.str();
  return src;
}

}  // namespace

void ResolvePolicyDefaults(RenderJobSettings& job) {
  if (job.policy.empty()) {
    if (job.plant.empty()) job.plant = "cartpole";
    return;
  }
  std::error_code ec;
  if (!fs::is_regular_file(job.policy, ec)) throw ConfigError("--policy " + job.policy + ": no such file");
  const fs::path result(job.policy);
  const fs::path cfg = (result.has_parent_path() ? result.parent_path() : fs::path(".")) / "config.json";
  if (!fs::exists(cfg))
    throw ConfigError("--policy " + job.policy + ": no config.json beside it (the settings that give n and b)");
  const Config c = ConfigFromFile(cfg.string(), Config{});
  const std::string plant = ToString(c.plant);
  if (job.plant.empty()) job.plant = plant;
  if (job.plant != plant)
    throw ConfigError("--plant " + job.plant + " conflicts with --policy " + job.policy + ", a " + plant + " policy");
  if (job.model.empty() && c.backend == BackendKind::kMujoco && !c.model.empty()) job.model = c.model;
}

std::vector<int> ParseUnitList(const std::string& text) {
  std::vector<int> units;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t pos = 0;
    int u = -1;
    try {
      u = std::stoi(item, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    if (item.empty() || pos != item.size() || u < 0)
      throw ConfigError("--lesion expects comma-separated unit indices such as 2,5, got \"" + text + "\"");
    units.push_back(u);
  }
  if (units.empty()) throw ConfigError("--lesion expects at least one unit index");
  return units;
}

RenderJobResult RunRenderJob(const RenderJobSettings& settings) {
  RenderJobSettings job = settings;
  ResolvePolicyDefaults(job);
  const PlantKind kind = ParsePlantKind(job.plant);
  const bool cart = kind == PlantKind::kCartPole;
  const bool mjcf = kind == PlantKind::kMjcf;
  if (mjcf && job.policy.empty())
    throw ConfigError("render --plant mjcf needs --policy result.json (a policy learned with epinet learn --model FILE)");
  if (!(job.theta0_deg > -90 && job.theta0_deg < 90)) throw ConfigError("--theta0 must lie in (-90, 90) degrees");
  if (job.duration_s < 0 || job.duration_s > 3600) throw ConfigError("--duration must lie in [0, 3600] s");

  // Everything that can be checked without learning, before any work.
  const Settings learn_settings = job.policy.empty() ? LearningSettings(job) : Settings{};
  CheckOutputs(job.out, job.render.width, job.render.height);
  // Locked and proved writable before the work; frames are staged and appear together.
  std::optional<OutputFile> video_file;
  std::optional<OutputSet> frames_set;
  if (!job.out.video_path.empty()) video_file.emplace(job.out.video_path, "--out");
  if (!job.out.frames_dir.empty()) frames_set.emplace(job.out.frames_dir, "--frames", ReplacingSet("frame_000000.png"));
  std::optional<Source> loaded;
  if (mjcf) loaded = LoadPolicy(job);
  // The generic plant: its backend knows the mapping and the operating point.
  std::unique_ptr<MujocoBackend> generic;
  if (mjcf) generic = std::make_unique<MujocoBackend>(loaded->problem.settings);
  const std::string model_path =
      mjcf ? generic->model_path() : job.model.empty() ? DefaultModelPath(ParsePlantKind(job.plant)) : job.model;
  const MjModelPtr model = mjcf ? generic->model() : LoadMujocoModel(model_path);
  const JointMapping mapping = mjcf ? generic->mapping() : ResolveMapping(model.get(), {}, {}, 2, cart ? 1 : 2);
  if (!mjcf) CheckPlantJoints(model.get(), mapping, kind);
  if (job.out.fps * model->opt.timestep > 1.0 + 1e-9)
    throw ConfigError("--fps " + Format("%g", job.out.fps) + " exceeds the model's substep rate " +
                      Format("%g", 1.0 / model->opt.timestep) + "/s");
  if (!job.policy.empty() && !loaded) loaded = LoadPolicy(job);
  const Settings& ps = loaded ? loaded->problem.settings : learn_settings;
  {
    std::set<int> seen;
    for (int u : job.lesion) {
      if (u >= ps.n)
        throw ConfigError("lesion unit " + std::to_string(u) + " is out of range [0, " + std::to_string(ps.n) + ")");
      if (!seen.insert(u).second) throw ConfigError("lesion unit " + std::to_string(u) + " is listed twice");
    }
  }
  RenderSettings rs = job.render;
  rs.target = ps.target;
  rs.target_tolerance = PointMassTaskBound(ps);
  if (mjcf) {
    rs.mapped_qpos_adr = mapping.qpos_adr;
    rs.mapped_names = mapping.joint_names;
    rs.mapped_origin.resize(mapping.m());
    for (int i = 0; i < mapping.m(); ++i) {
      rs.mapped_is_hinge.push_back(model->jnt_type[mapping.joints[i]] == mjJNT_HINGE);
      rs.mapped_origin(i) = generic->operating_point().qpos(mapping.qpos_adr[i]);
    }
  }
  EpisodeRenderer renderer(model.get(), kind, rs);  // checks the size and the camera

  Source src = loaded ? std::move(*loaded) : LearnPolicy(learn_settings);
  const Problem& pr = src.problem;
  Eigen::VectorXd origin;
  if (!cart && !mjcf) origin = pr.settings.target;
  std::unique_ptr<MujocoPlant> plant_ptr;
  if (mjcf) {
    Problem gp = pr;
    generic->Prepare(gp);
    gp.b = pr.b;
    plant_ptr = generic->MakeMujocoPlant(gp);
  } else {
    plant_ptr = std::make_unique<MujocoPlant>(model, mapping, pr.b, pr.settings.dt, origin);
  }
  MujocoPlant& plant = *plant_ptr;
  const double duration = job.duration_s > 0 ? job.duration_s : (cart || mjcf ? 8.0 : 10.0);
  const int T = std::max(1, static_cast<int>(std::lround(duration / pr.settings.dt)));
  Eigen::VectorXd Omega0 = TaskInitialState(pr, job.theta0_deg);
  if (mjcf && job.theta0_set) {
    // --theta0: the first mapped hinge at that angle (else the first slide at 5 cm).
    Omega0.setZero();
    int first = -1;
    for (int i = 0; i < mapping.m() && first < 0; ++i)
      if (rs.mapped_is_hinge[i]) first = i;
    if (first >= 0) Omega0(first) = job.theta0_deg * kDeg;
    else Omega0(0) = 0.05;
  } else if (mjcf) {
    // The task check's start (every mapped joint at +initial_spread, docs/method.md §9) scaled
    // up until its largest hinge is at 1° or its largest slide at 1 cm: visible, and still where
    // the linearisation the policy was learned on holds.
    double scale = std::numeric_limits<double>::infinity();
    for (int i = 0; i < mapping.m(); ++i) {
      const double s = std::abs(Omega0(i));
      if (s > 0) scale = std::min(scale, (rs.mapped_is_hinge[i] ? kMjcfRenderHinge : kMjcfRenderSlide) / s);
    }
    if (std::isfinite(scale)) Omega0.head(mapping.m()) *= scale;
    // Shrink it by 4 at a time (at most 6 times) while the noise-free closed loop from it clamps
    // a control or meets a joint limit within the episode: tight ctrlranges (dm_control's
    // acrobot) end the small-signal region sooner.
    plant.SetLesion({});
    Eigen::VectorXd O, u;
    for (int tries = 0; tries < 6; ++tries) {
      const LimitCounts before = plant.limit_counts();
      plant.Reset(Omega0);
      O = Omega0;
      bool finite = true;
      for (int t = 0; t < T && finite; ++t) {
        u = src.W * O;
        O = plant.Step(u);
        finite = O.allFinite();
      }
      const LimitCounts after = plant.limit_counts();
      if (finite && after.ctrl_clamped == before.ctrl_clamped && after.joint_limit == before.joint_limit) break;
      Omega0 *= 0.25;
    }
  }

  std::vector<RecordedEpisode> episodes;
  std::vector<TitleCard> cards;
  auto quality = [&](const RecordedEpisode& ep, bool fell) {
    if (ep.frames.empty()) return std::string();
    if (mjcf) {
      double mx = 0;
      for (const RecordedFrame& f : ep.frames) mx = std::max(mx, renderer.TaskQuantity(f.qpos));
      const double last = renderer.TaskQuantity(ep.frames.back().qpos);
      return "max deviation " + Format("%.3g", mx) + ", final " + Format("%.2g", last);
    }
    if (cart) {
      double mx = 0;
      for (const RecordedFrame& f : ep.frames) mx = std::max(mx, std::abs(f.qpos(mapping.qpos_adr[1])));
      return fell ? std::string("the pole falls") : "max |theta| " + Format("%.2f deg", mx / kDeg);
    }
    const RecordedFrame& f = ep.frames.back();
    const Eigen::Vector2d p(f.qpos(mapping.qpos_adr[0]), f.qpos(mapping.qpos_adr[1]));
    return "final distance to target " + Format("%.3f", (p - pr.settings.target).norm());
  };
  if (job.learning) {
    for (const IterationRecord& rec : src.history) {
      RecordedEpisode header;
      header.k = rec.k;
      header.title = "learning: policy W_" + std::to_string(rec.k);
      std::vector<int> lesion;
      if (job.lesion_at == "render" || rec.lesioned) lesion = job.lesion;
      header.lesion = lesion;
      plant.SetLesion(lesion);
      bool fell = false;
      episodes.push_back(RunEpisode(plant, rec.W, Omega0, T, job.out.fps, header, cart, &fell));
      std::string sub = src.W_star.size() ? "|W_k - W*| / |W*| = " + Format("%.2e", RelErr(rec.W, src.W_star)) : "";
      const std::string q = quality(episodes.back(), fell);
      if (!q.empty()) sub += (sub.empty() ? "" : ",  ") + q;
      if (!lesion.empty()) sub += ",  lesioned";
      cards.push_back({"episode " + std::to_string(rec.k), sub});
    }
    // A run that diverged ended in an episode of the last W with no record (no regression was
    // solved): show it too, it is the episode in which the lesion or the policy failed.
    if (src.diverged) {
      const int k = src.history.empty() ? 0 : src.history.back().k + 1;
      RecordedEpisode header;
      header.k = k;
      header.title = "learning: policy W_" + std::to_string(k) + " (diverged)";
      std::vector<int> lesion;
      if (job.lesion_at == "render" || (src.lesion_episode >= 0 && k >= src.lesion_episode)) lesion = job.lesion;
      header.lesion = lesion;
      plant.SetLesion(lesion);
      bool fell = false;
      episodes.push_back(RunEpisode(plant, src.W, Omega0, T, job.out.fps, header, cart, &fell));
      std::string sub = "learning diverged";
      const std::string q = quality(episodes.back(), fell);
      if (!q.empty()) sub += ",  " + q;
      if (!lesion.empty()) sub += ",  lesioned";
      cards.push_back({"episode " + std::to_string(k), sub});
    }
  } else {
    RecordedEpisode header;
    header.title = job.policy.empty() ? "learned policy" : "policy " + fs::path(job.policy).parent_path().filename().string();
    if (header.title == "policy ") header.title = "policy";
    header.lesion = job.lesion;
    plant.SetLesion(job.lesion);
    bool fell = false;
    episodes.push_back(RunEpisode(plant, src.W, Omega0, T, job.out.fps, header, cart, &fell));
    cards.push_back({header.title, quality(episodes.back(), fell)});
  }

  renderer.FrameEpisodes(episodes);
  RenderJobResult res;
  OutputSettings out = job.out;
  out.title_cards = out.title_cards || job.learning;
  if (frames_set) out.frames_dir = frames_set->staging();
  res.stats = RenderEpisodes(renderer, episodes, out, cards);
  if (frames_set) frames_set->Commit();
  if (video_file) video_file->Commit();
  res.episodes = static_cast<int>(episodes.size());
  for (const RecordedEpisode& ep : episodes)
    if (!ep.frames.empty()) res.simulated_s += ep.frames.back().time;
  res.policy_source = src.description;
  return res;
}

}  // namespace epinet::render
