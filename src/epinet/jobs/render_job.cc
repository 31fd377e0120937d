#include "epinet/jobs/render_job.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "epinet/backends/mujoco_backend.h"
#include "epinet/core/format.h"
#include "epinet/core/io.h"
#include "epinet/core/math.h"
#include "epinet/core/output_set.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/mujoco/model.h"
#include "epinet/mujoco/plant.h"
#include "epinet/plants/problem.h"
#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"

namespace epinet::render {
namespace {

namespace fs = std::filesystem;

json ReadJson(const std::string& path) { return ReadJsonFile(path); }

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
// time; an episode that falls by the plant's rule is followed for one more second, then cut.
RecordedEpisode RunEpisode(MujocoPlant& plant, const Problem& pr, const Eigen::MatrixXd& W,
                           const Eigen::VectorXd& Omega0, int T, double fps, RecordedEpisode header, bool* fell) {
  const std::function<bool(const Eigen::VectorXd&)> fell_rule = pr.plant().Fell(pr.settings);
  const int grace = static_cast<int>(std::lround(1.0 / plant.dt()));
  int after_fall = -1;
  *fell = false;
  ClosedLoopOptions o;
  o.steps = T;
  o.stop = [&](const Eigen::VectorXd& Omega) {
    if (fell_rule && after_fall < 0 && fell_rule(Omega)) {
      *fell = true;
      after_fall = 0;
    }
    return after_fall >= 0 && ++after_fall > grace;
  };
  ClosedLoopResult r;
  RecordedEpisode ep = RecordClosedLoop(plant, W, Omega0, o, fps, std::move(header), &r);
  if (r.diverged) *fell = true;
  return ep;
}

Settings LearningSettings(const RenderJobSettings& job) {
  Config s;
  if (!job.config.empty()) s = ConfigFromFile(job.config, s);
  for (const std::string& a : job.sets) ApplySetArgument(s, a);
  s.values.plant = job.plant;
  if (job.seed) s.Set("seed", *job.seed);
  if (s.values.backend != BackendKind::kLinear)
    throw ConfigError(std::string("epinet render learns on the linear model; to render a policy learned on the \"") +
                      ToString(s.values.backend) + "\" backend, run epinet learn --backend " +
                      ToString(s.values.backend) + " and pass --policy");
  s.values.lesion.reset();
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
    s.values.lesion = ls;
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
  if (c.values.plant != job.plant)
    throw ConfigError(job.policy + " is a " + c.values.plant + " policy, not " + job.plant);
  const PlantSpec& spec = FindPlant(job.plant);
  // Only b and the shapes are needed here: the linear model gives them where the plant has one.
  if (spec.has_linear_model()) c.values.backend = BackendKind::kLinear;
  c.values.lesion.reset();
  c.values.W0 = InitialPolicy::kZero;  // the policy is W; W0 is not needed
  if (!spec.has_linear_model() && !job.model.empty()) c.Set("model", job.model);
  ResolveOptions options;
  options.allow_unused_keys = true;  // a MuJoCo run's keys, read back for its b and shapes
  const Settings s = Resolve(c, options);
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
    if (job.plant.empty()) job.plant = DefaultStudyPlant().name();
    return;
  }
  if (!job.config.empty() || !job.sets.empty())
    throw ConfigError("--config and --set are settings for learning first; --policy " + job.policy +
                      " renders a policy already learned (its own config.json gives its settings)");
  std::error_code ec;
  if (!fs::is_regular_file(job.policy, ec)) throw ConfigError("--policy " + job.policy + ": no such file");
  const fs::path result(job.policy);
  const fs::path cfg = (result.has_parent_path() ? result.parent_path() : fs::path(".")) / "config.json";
  if (!fs::exists(cfg))
    throw ConfigError("--policy " + job.policy + ": no config.json beside it (the settings that give n and b)");
  const Config c = ConfigFromFile(cfg.string(), Config{});
  const std::string plant = c.values.plant;
  if (job.plant.empty()) job.plant = plant;
  if (job.plant != plant)
    throw ConfigError("--plant " + job.plant + " conflicts with --policy " + job.policy + ", a " + plant + " policy");
  if (job.model.empty() && c.values.backend == BackendKind::kMujoco && !c.values.model.empty())
    job.model = c.values.model;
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
  const PlantSpec& spec = FindPlant(job.plant);
  if (!spec.has_linear_model() && job.policy.empty())
    throw ConfigError(std::string("render --plant ") + spec.name() +
                      " needs --policy result.json (a policy learned with epinet learn --model FILE)");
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
  if (!job.policy.empty()) loaded = LoadPolicy(job);
  const Settings& ps = loaded ? loaded->problem.settings : learn_settings;
  // The MuJoCo model the episodes run on: the policy's (or --model), mapped as the plant maps it.
  Settings model_settings = ps;
  if (!job.model.empty()) model_settings.model = job.model;
  const MujocoBackend backend(model_settings);
  const MjModelPtr& model = backend.model();
  if (job.out.fps * model->opt.timestep > 1.0 + 1e-9)
    throw ConfigError("--fps " + Format("%g", job.out.fps) + " exceeds the model's substep rate " +
                      Format("%g", 1.0 / model->opt.timestep) + "/s");
  {
    std::set<int> seen;
    for (int u : job.lesion) {
      if (u >= ps.n)
        throw ConfigError("lesion unit " + std::to_string(u) + " is out of range [0, " + std::to_string(ps.n) + ")");
      if (!seen.insert(u).second) throw ConfigError("lesion unit " + std::to_string(u) + " is listed twice");
    }
  }

  Source src = loaded ? std::move(*loaded) : LearnPolicy(learn_settings);
  const Problem& pr = src.problem;
  EpisodeRenderer renderer(model.get(), spec.View(pr, backend.info()), job.render);  // checks the size and the camera
  std::unique_ptr<MujocoPlant> plant_ptr = backend.MakeMujocoPlant(pr);
  MujocoPlant& plant = *plant_ptr;
  const double duration = job.duration_s > 0 ? job.duration_s : spec.render_seconds();
  const int T = std::max(1, static_cast<int>(std::lround(duration / pr.settings.dt)));
  plant.SetLesion({});
  const std::optional<double> amplitude = job.theta0_set ? std::optional<double>(job.theta0_deg) : std::nullopt;
  const Eigen::VectorXd Omega0 = spec.RenderStart(pr, backend.info(), plant, src.W, T, amplitude)
                                     .value_or(TaskInitialState(pr, job.theta0_deg));

  std::vector<RecordedEpisode> episodes;
  std::vector<TitleCard> cards;
  auto quality = [&](const RecordedEpisode& ep, bool fell) {
    if (ep.frames.empty()) return std::string();
    std::vector<Eigen::VectorXd> qpos;
    for (const RecordedFrame& f : ep.frames) qpos.push_back(f.qpos);
    return spec.DescribeEpisode(pr, backend.info(), qpos, fell);
  };
  auto episode = [&](const Eigen::MatrixXd& W, RecordedEpisode header, std::vector<int> lesion, bool* fell) {
    header.lesion = lesion;
    plant.SetLesion(lesion);
    return RunEpisode(plant, pr, W, Omega0, T, job.out.fps, std::move(header), fell);
  };
  if (job.learning) {
    for (const IterationRecord& rec : src.history) {
      RecordedEpisode header;
      header.k = rec.k;
      header.title = "learning: policy W_" + std::to_string(rec.k);
      std::vector<int> lesion;
      if (job.lesion_at == "render" || rec.lesioned) lesion = job.lesion;
      bool fell = false;
      episodes.push_back(episode(rec.W, header, lesion, &fell));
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
      bool fell = false;
      episodes.push_back(episode(src.W, header, lesion, &fell));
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
    bool fell = false;
    episodes.push_back(episode(src.W, header, job.lesion, &fell));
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
