// `epinet learn`.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "epinet/cli/cli.h"
#include "epinet/cli/commands.h"
#include "epinet/core/output_set.h"
#include "epinet/backends/factory.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/mujoco/model.h"
#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"

namespace epinet {
namespace {

struct LearnFlags {
  std::string plant, config, out, backend, model, keyframe;
  std::vector<std::string> joints, actuators, sets;
  std::optional<long long> seed;
  bool quiet = false;
};

Settings ResolveLearnSettings(const LearnFlags& f) {
  Config s;
  if (!f.config.empty()) s = ConfigFromFile(f.config, s);
  ApplySetArguments(s, f.sets);
  if (!f.plant.empty()) s.Set("plant", f.plant);
  if (!f.backend.empty()) s.Set("backend", f.backend);
  if (!f.model.empty()) s.Set("model", f.model);
  if (!f.keyframe.empty()) s.Set("keyframe", f.keyframe);
  if (!f.joints.empty()) s.Set("joints", f.joints);
  if (!f.actuators.empty()) s.Set("actuators", f.actuators);
  ApplyModelRules(s, f.plant.empty() && !f.model.empty());  // --model alone: the plant that takes any model
  if (f.seed) {
    if (*f.seed < 0) throw ConfigError("--seed must be non-negative");
    s.Set("seed", *f.seed);
  }
  return Resolve(s);
}

int DoLearn(const LearnFlags& f) {
  const Settings s = ResolveLearnSettings(f);
  const std::string out =
      !f.out.empty() ? f.out
      : PlantOf(s).takes_any_model()
          ? "runs/learn-" + s.plant + "-" + std::filesystem::path(s.model).stem().string()
          : "runs/learn-" + s.plant + "-" + ToString(s.backend);
  OutputSet set(out, "--out", ReplacingSet("result.json"));  // locked, proved writable; the files appear together at Commit
  if (s.backend == BackendKind::kMujoco) RouteMujocoWarningsToStderr();
  const std::unique_ptr<PlantBackend> backend = MakeBackend(s);  // loads and checks a MuJoCo model
  const LearnReport rep = RunLearn(s, *backend);
  WriteLearnOutputs(set.staging(), rep);
  set.Commit();
  if (!f.quiet) std::cout << LearnSummary(rep) << "  output     " << out << "/\n";
  // A run that did not succeed is not an error of the input or the program: its outputs stand,
  // and the status says so (kExitRunFailed, with one line on stderr also under --quiet).
  if (const std::string why = LearnFailure(rep); !why.empty()) {
    std::cerr << "epinet learn: the run did not succeed: " << why << " (exit " << kExitRunFailed << ")\n";
    return kExitRunFailed;
  }
  return kExitSuccess;
}

}  // namespace

Subcommand AddLearnCommand(CLI::App& app) {
  auto flags = std::make_shared<LearnFlags>();
  CLI::App* learn = app.add_subcommand(
      "learn", "Learn W with Algorithm 1 and compare it with the known-model optimum W*.");
  learn->add_option("--plant", flags->plant, PlantChoicesHelp() + " (overrides the config; default pointmass)")
      ->check(CLI::IsMember(PlantNames()));
  learn->add_option("--config", flags->config, ConfigHelp());
  AddSetOption(learn, flags->sets);
  learn->add_option("--backend", flags->backend,
                    "linear (the paper's Euler model) | mujoco (MuJoCo physics, models/PLANT.xml or --model) (overrides "
                    "the config; default linear, mujoco for a plant without a linear model)")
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
  learn->add_option("--seed", flags->seed, "random seed (b, exploration noise, initial states)" + KeyDefault("seed"));
  learn->add_option("--out", flags->out, "output directory (default runs/learn-PLANT-BACKEND)");
  learn->add_flag("--quiet", flags->quiet,
                  "print nothing on success (a run that did not succeed still says so in one line on stderr, exit 3)");
  return {learn, [flags] { return DoLearn(*flags); }};
}

}  // namespace epinet
