// `epinet learn`.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "epinet/cli/commands.h"
#include "epinet/core/output_set.h"
#include "epinet/setup/settings.h"
#include "epinet/backends/factory.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/backends/mujoco_backend.h"

namespace epinet {
namespace {

struct LearnFlags {
  std::string plant, config, out, backend, model, keyframe;
  std::vector<std::string> joints, actuators;
  std::optional<long long> seed;
  bool quiet = false;
};

Settings ResolveLearnSettings(const LearnFlags& f) {
  Config s;
  if (!f.config.empty()) s = ConfigFromFile(f.config, s);
  if (!f.plant.empty()) s.plant = ParsePlantKind(f.plant);
  if (!f.backend.empty()) {
    s.backend = ParseBackendKind(f.backend);
    s.backend_set = true;
  }
  if (!f.model.empty()) s.model = f.model;
  if (!f.keyframe.empty()) s.keyframe = f.keyframe;
  if (!f.joints.empty()) s.joints = f.joints;
  if (!f.actuators.empty()) s.actuators = f.actuators;
  ApplyModelRules(s, f.plant.empty() && !f.model.empty());  // --model alone: the MJCF plant
  if (f.seed) {
    if (*f.seed < 0) throw ConfigError("--seed must be non-negative");
    s.seed = static_cast<std::uint64_t>(*f.seed);
  }
  return ResolveSettings(s);
}

int DoLearn(const LearnFlags& f) {
  const Settings s = ResolveLearnSettings(f);
  const std::string out =
      !f.out.empty() ? f.out
      : s.plant == PlantKind::kMjcf
          ? "runs/learn-mjcf-" + std::filesystem::path(s.model).stem().string()
          : std::string("runs/learn-") + ToString(s.plant) + "-" + ToString(s.backend);
  OutputSet set(out, "--out", ReplacingSet("result.json"));  // locked, proved writable; the files appear together at Commit
  if (s.backend == BackendKind::kMujoco) RouteMujocoWarningsToStderr();
  const std::unique_ptr<PlantBackend> backend = MakeBackend(s);  // loads and checks a MuJoCo model
  const LearnReport rep = RunLearn(s, *backend);
  WriteLearnOutputs(set.staging(), rep);
  set.Commit();
  if (!f.quiet) std::cout << LearnSummary(rep) << "  output     " << out << "/\n";
  return 0;
}

}  // namespace

Subcommand AddLearnCommand(CLI::App& app) {
  auto flags = std::make_shared<LearnFlags>();
  CLI::App* learn = app.add_subcommand(
      "learn", "Learn W with Algorithm 1 and compare it with the known-model optimum W*.");
  learn->add_option("--plant", flags->plant,
                    "pointmass | cartpole | mjcf (any MJCF model's slide/hinge joints, MuJoCo only; the default "
                    "when --model is given without a plant) (overrides the config)")
      ->check(CLI::IsMember(PlantNames()));
  learn->add_option("--config", flags->config,
                    "JSON config; every key optional, defaults = the paper's values. Keys: plant, "
                    "backend, n, dt, gamma, T, sigma2, seed, tol, max_iter, W0 (\"zero\" | \"nominal\" | "
                    "\"paper\" | matrix), lesion {units: [...], at: k | \"converged\"}, solver (auto | qr | "
                    "colpiv_qr | csne | cholqr2 | normal | mixed), divergence_bound, theta0_max (deg), target, physics; MuJoCo backend: model, "
                    "joints, actuators, fall_angle (deg, default 90); plant mjcf: keyframe, cost {qpos, qvel, x, u} "
                    "(scalar or per entry), initial_spread (per mapped joint); learner strategy: strategy (paper = "
                    "Algorithm 1 | anneal = discount annealing, learns from W0 = \"zero\" | reuse = "
                    "off-policy sample reuse), recover (fall back to annealing when the data show the "
                    "policy became inadmissible; default on for anneal), rollout_length (anneal, default "
                    "20), gamma0 (anneal, 0 = from data), batch, episode_length (reuse)");
  learn->add_option("--backend", flags->backend,
                    "linear (the paper's Euler model) | mujoco (MuJoCo physics, models/PLANT.xml or --model)")
      ->check(CLI::IsMember({"linear", "mujoco"}));
  learn->add_option("--model", flags->model,
                    "MJCF file: the generic plant mjcf, or with --plant P --backend mujoco a model of that plant "
                    "(default models/PLANT.xml)");
  learn->add_option("--keyframe", flags->keyframe,
                    "plant mjcf: the keyframe whose qpos/ctrl is the operating pose (default qpos0, zero ctrl), "
                    "refined to the nearest equilibrium");
  learn->add_option("--joints", flags->joints,
                    "MuJoCo joints carrying [p, theta] / [x, y], comma-separated (default: all, in model order)")
      ->delimiter(',');
  learn->add_option("--actuators", flags->actuators,
                    "MuJoCo actuators receiving F = b x, comma-separated (default: all, in model order)")
      ->delimiter(',');
  learn->add_option("--seed", flags->seed, "random seed (b, exploration noise, initial states)");
  learn->add_option("--out", flags->out, "output directory (default runs/learn-PLANT-BACKEND)");
  learn->add_flag("--quiet", flags->quiet, "print nothing on success");
  return {learn, [flags] { return DoLearn(*flags); }};
}

}  // namespace epinet
