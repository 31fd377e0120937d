// `epinet linearize`, `epinet gap` and `epinet roa`: the MuJoCo side of the study.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "epinet/cli/commands.h"
#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"
#include "epinet/core/io.h"
#include "epinet/core/output_set.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/jobs/gap_job.h"
#include "epinet/jobs/joint_gap_job.h"
#include "epinet/core/progress.h"
#include "epinet/jobs/linearize_job.h"
#include "epinet/jobs/roa_job.h"
#include "epinet/mujoco/model.h"

namespace epinet {
namespace {

struct LinearizeFlags {
  std::string model, plant = DefaultStudyPlant().name(), out, keyframe;
  std::vector<std::string> joints, actuators;
  double dt = 0.1, eps = kLinearizeEps;
  bool quiet = false;
};

int DoLinearize(const LinearizeFlags& f) {
  RouteMujocoWarningsToStderr();
  const std::string model = f.model.empty() ? FindPlant(f.plant).DefaultModelPath() : f.model;
  if (model.empty()) throw ConfigError("linearize --plant " + f.plant + " needs --model FILE");
  const std::string stem = std::filesystem::path(model).stem().string();
  const std::string out = f.out.empty() ? "runs/linearize-" + stem + ".json" : f.out;
  if (!(f.dt > 0) || f.dt > 3600) throw ConfigError("--dt must lie in (0, 3600] seconds, got " + std::to_string(f.dt));
  if (!(f.eps > 0) || f.eps > 1) throw ConfigError("--eps must lie in (0, 1], got " + std::to_string(f.eps));
  OutputFile file(out, "--out");  // locked and proved writable before the work
  const LinearizeReport r = RunLinearize(model, f.joints, f.actuators, f.dt, f.eps, f.keyframe);
  WriteFileAtomic(out, LinearizeReportJson(r).dump(2) + "\n");
  file.Commit();
  if (!f.quiet) std::cout << LinearizeReportTable(r) << "  output " << out << "\n";
  return 0;
}

// A study's config: --config, then --set in order (as learn reads them).
Config StudyConfig(const std::string& file, const std::vector<std::string>& sets) {
  Config s;
  if (!file.empty()) s = ConfigFromFile(file, s);
  ApplySetArguments(s, sets);
  return s;
}

// The MuJoCo studies' common flags on top: the backend, --model and --seed.
void OnMujoco(Config& s, const std::string& model, const std::optional<long long>& seed) {
  s.values.backend = BackendKind::kMujoco;
  if (!model.empty()) s.Set("model", model);
  if (seed) {
    if (*seed < 0) throw ConfigError("--seed must be non-negative");
    s.Set("seed", *seed);
  }
}

constexpr int kMaxGapGrid = 100000;  // initial angles of the gap grid

struct GapFlags {
  std::string plant = DefaultStudyPlant().name(), config, out, model;
  std::vector<std::string> sets;
  std::optional<long long> seed;
  GapSettings gap;
  JointGapSettings mjcf;
  bool no_plot = false, quiet = false;
};

int DoGap(const GapFlags& f) {
  RouteMujocoWarningsToStderr();
  Config s = StudyConfig(f.config, f.sets);
  s.values.plant = f.plant;
  OnMujoco(s, f.model, f.seed);
  const PlantSpec& spec = FindPlant(f.plant);
  if (spec.takes_any_model()) {  // the generic model's gap (docs/method.md §9)
    const std::string out =
        f.out.empty() ? "runs/gap-" + f.plant + "-" + std::filesystem::path(s.values.model).stem().string() : f.out;
    Resolve(s);  // checks the config and the model before any work
    OutputSet set(out, "--out", ReplacingSet("gap.json"));
    const JointGapResult r = RunJointGap(s, f.mjcf);
    WriteJointGapOutputs(set.staging(), r);
    const std::string note = f.no_plot ? std::string() : PlotGap(set.staging());  // gap.png: scripts/plot_gap.py
    set.Commit();
    if (!f.quiet) std::cout << JointGapSummary(r) << "  output     " << out << "/\n";
    if (!note.empty()) std::cerr << "epinet gap: " << note << "\n";
    return 0;
  }
  Resolve(s);  // checks the config before any work
  for (size_t i = 0; i < f.gap.train_theta0_max_deg.size(); ++i) {
    const double r = f.gap.train_theta0_max_deg[i];
    if (!(r >= 0 && r < 180)) throw ConfigError("--train-theta0-max values must lie in [0, 180) degrees");
    for (size_t j = 0; j < i; ++j)  // a range twice would learn and report the same controller twice
      if (f.gap.train_theta0_max_deg[j] == r)
        throw ConfigError("--train-theta0-max lists " + CsvNumber(r) + " twice");
  }
  if (!(f.gap.theta0_max_deg > 0 && f.gap.theta0_max_deg < 180))
    throw ConfigError("--theta0-max must lie in (0, 180) degrees");
  if (!(f.gap.theta0_step_deg > 0) || f.gap.theta0_max_deg / f.gap.theta0_step_deg > kMaxGapGrid)
    throw ConfigError("--theta0-step must be positive and give at most " + std::to_string(kMaxGapGrid) +
                      " grid angles up to --theta0-max");
  const std::string out = f.out.empty() ? "runs/gap-" + f.plant : f.out;
  OutputSet set(out, "--out", ReplacingSet("gap.csv"));
  GapSettings g = f.gap;
  ProgressBar bar("gap", 0, "episodes", !f.quiet);
  g.progress = [&bar](long long done, long long total) { bar.Update(done, total, ""); };
  const GapResult r = RunGapStudy(s, g);
  bar.Finish();
  WriteGapOutputs(set.staging(), r);
  std::string plot_note;
  if (spec.Gap().sweep && !f.no_plot) plot_note = PlotGap(set.staging());
  set.Commit();
  if (!f.quiet) std::cout << GapSummary(r) << "  output     " << out << "/\n";
  if (!plot_note.empty()) std::cerr << "epinet gap: " << plot_note << "\n";
  return 0;
}

struct RoaFlags {
  std::string plant, config, out, model;
  std::vector<std::string> sets, x_range, y_range;
  std::optional<long long> seed;
  RoaSettings roa;
  bool no_plot = false, quiet = false;
};

std::optional<std::pair<double, double>> ParseRange(const std::vector<std::string>& v, const char* flag) {
  if (v.empty()) return std::nullopt;
  if (v.size() != 2) throw ConfigError(std::string(flag) + " takes LO,HI");
  double lo = 0, hi = 0;
  try {
    size_t a = 0, b = 0;
    lo = std::stod(v[0], &a);
    hi = std::stod(v[1], &b);
    if (a != v[0].size() || b != v[1].size()) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    throw ConfigError(std::string(flag) + " takes two numbers LO,HI, got \"" + v[0] + "," + v[1] + "\"");
  }
  return std::make_pair(lo, hi);
}

int DoRoa(RoaFlags f) {
  RouteMujocoWarningsToStderr();
  Config s = StudyConfig(f.config, f.sets);
  // Without --plant the study is on the plant of the first policy (and its model), else the
  // config's plant.
  if (f.plant.empty() && !f.roa.policies.empty()) {
    const std::filesystem::path dir = std::filesystem::path(f.roa.policies[0]).parent_path();
    const std::filesystem::path cfg = (dir.empty() ? std::filesystem::path(".") : dir) / "config.json";
    std::error_code ec;
    if (!std::filesystem::is_regular_file(f.roa.policies[0], ec))
      throw ConfigError("--policy " + f.roa.policies[0] + ": no such file");
    if (!std::filesystem::exists(cfg, ec))
      throw ConfigError("--policy " + f.roa.policies[0] + ": no config.json beside it (the settings that give n and b)");
    const Config pc = ConfigFromFile(cfg.string(), Config{});
    s.values.plant = pc.values.plant;
    if (f.model.empty() && pc.given.count("model") && !s.given.count("model")) s.Set("model", pc.values.model);
  } else if (!f.plant.empty()) {
    s.values.plant = f.plant;
  } else if (!s.given.count("plant")) {
    // A model without a plant is a generic model, as for learn.
    s.values.plant = (f.model.empty() && !s.given.count("model") ? DefaultStudyPlant() : AnyModelPlant()).name();
  }
  OnMujoco(s, f.model, f.seed);
  f.roa.x_range = ParseRange(f.x_range, "--x-range");
  f.roa.y_range = ParseRange(f.y_range, "--y-range");
  if (f.roa.jobs < 0 || f.roa.jobs > 4096) throw ConfigError("--jobs must lie in [0, 4096]");
  const Settings resolved = Resolve(s);  // checks the config and the model before any work
  ResolveRoaAxes(s, f.roa);               // and the slice
  const std::string stem = FindPlant(resolved.plant).takes_any_model()
                               ? "-" + std::filesystem::path(resolved.model).stem().string()
                               : std::string();
  const std::string out = f.out.empty() ? "runs/roa-" + resolved.plant + stem : f.out;
  OutputSet set(out, "--out", ReplacingSet("roa.json"));
  ProgressBar bar("roa", 0, "episodes", !f.quiet);
  f.roa.progress = [&bar](long long done, long long total) { bar.Update(done, total, ""); };
  const RoaResult r = RunRoa(s, f.roa);
  bar.Finish();
  WriteRoaOutputs(set.staging(), r);
  const std::string note = f.no_plot ? std::string() : PlotRoa(set.staging());
  set.Commit();
  if (!f.quiet) std::cout << RoaSummaryText(r) << "  output     " << out << "/\n";
  if (!note.empty()) std::cerr << "epinet roa: " << note << "\n";
  return 0;
}

}  // namespace

Subcommand AddRoaCommand(CLI::App& app) {
  auto f = std::make_shared<RoaFlags>();
  CLI::App* c = app.add_subcommand(
      "roa",
      "Regions of attraction on MuJoCo (docs/roa.md): a 2-D slice of initial states, each controller (W* of\n"
      "MuJoCo's linearisation, W* of the paper's model for the paper's plants, every --policy) run\n"
      "noise-free from each grid point on MuJoCo and on its linearisation, and the inner estimates that\n"
      "sampling certifies for V = Omega'P Omega (P from the known model's Lyapunov equation, and from the\n"
      "learned H); writes roa.csv, roa_summary.csv, certificates.csv, roa.json, roa.png and roa.svg.");
  c->add_option("--plant", f->plant, "plant (default: the first --policy's; with --model " +
                                         std::string(AnyModelPlant().name()) + "; else " +
                                         std::string(DefaultStudyPlant().name()) + ")")
      ->check(CLI::IsMember(PlantNames()));
  c->add_option("--config", f->config, "JSON config (as for learn; the backend is MuJoCo)");
  AddSetOption(c, f->sets);
  c->add_option("--model", f->model, "MJCF file (default models/PLANT.xml, or the policy's)");
  c->add_option("--seed", f->seed, "random seed (b, the certificates' samples)" + KeyDefault("seed"));
  c->add_option("--policy", f->roa.policies, "result.json of epinet learn on this plant and model (repeatable)");
  c->add_option("--axes", f->roa.axes,
                "the slice: two of qpos:JOINT, qvel:JOINT (JOINT a mapped joint or #k), comma-separated (default: "
                "the plant's, e.g. qpos:hinge,qvel:hinge for the cart-pole; for a generic model the joint that "
                "dominates the least stable open-loop mode)")
      ->delimiter(',');
  c->add_option("--x-range", f->x_range, "LO,HI of the first axis in its unit (deg, deg/s, m, m/s)")->delimiter(',');
  c->add_option("--y-range", f->y_range, "LO,HI of the second axis")->delimiter(',');
  c->add_option("--points", f->roa.points, "grid points per axis")->capture_default_str();
  c->add_option("--samples", f->roa.samples, "full-state samples per certificate")->capture_default_str();
  c->add_option("--jobs", f->roa.jobs, "threads (0 = all cores); the results do not depend on it")
      ->capture_default_str();
  c->add_option("--out", f->out, "output directory (default runs/roa-PLANT)");
  c->add_flag("--no-plot", f->no_plot, "do not run scripts/plot_roa.py");
  c->add_flag("--quiet", f->quiet, "print nothing on success");
  return {c, [f] { return DoRoa(*f); }};
}

Subcommand AddGapCommand(CLI::App& app) {
  auto f = std::make_shared<GapFlags>();
  CLI::App* c = app.add_subcommand(
      "gap",
      "Nonlinear-vs-linearised gap study: W* of the paper's Euler model, W* of MuJoCo's linearisation, W\n"
      "learned on the linear model and W learned on MuJoCo (per training range) run noise-free from a grid\n"
      "of initial angles on the linear model and on MuJoCo; writes gap.csv, gap_trajectories.csv,\n"
      "openloop.csv, gap.json and gap.png.");
  std::string plants;
  for (const PlantSpec* p : Plants())
    plants += (plants.empty() ? "" : " | ") + std::string(p->name()) +
              (p->takes_any_model() ? " (--model FILE: W* of its linearisation from a grid of perturbations of one "
                                      "joint, on MuJoCo and on the linearisation)"
               : p->Gap().sweep     ? " (the study: a grid of initial angles)"
                                    : " (a sanity check: no gap expected)");
  c->add_option("--plant", f->plant, plants)->check(CLI::IsMember(PlantNames()))->capture_default_str();
  c->add_option("--config", f->config, "JSON config (as for learn; backend is ignored: both are used; default: none)");
  AddSetOption(c, f->sets);
  c->add_option("--model", f->model, "MJCF file (default models/PLANT.xml)");
  c->add_option("--seed", f->seed, "random seed (b, exploration noise, initial states)" + KeyDefault("seed"));
  c->add_option("--theta0-max", f->gap.theta0_max_deg, "largest initial angle of the grid (deg)")->capture_default_str();
  c->add_option("--theta0-step", f->gap.theta0_step_deg, "grid step (deg)")->capture_default_str();
  c->add_option("--train-theta0-max", f->gap.train_theta0_max_deg,
                "training ranges theta0_max (deg) of the controllers learned on MuJoCo, comma-separated")
      ->delimiter(',')
      ->capture_default_str();
  const std::string any = std::string("plant ") + AnyModelPlant().name() + ": ";
  c->add_option("--joint", f->mjcf.joint, any + "the mapped joint to perturb (default: the first hinge)");
  c->add_option("--max", f->mjcf.max, any + "largest perturbation, deg (hinge) or m (slide); default 60 / 0.5");
  c->add_option("--points", f->mjcf.points, any + "grid points")->capture_default_str();
  c->add_option("--out", f->out, "output directory (default runs/gap-PLANT)");
  c->add_flag("--no-plot", f->no_plot, "do not run scripts/plot_gap.py");
  c->add_flag("--quiet", f->quiet, "print nothing on success");
  return {c, [f] { return DoGap(*f); }};
}

Subcommand AddLinearizeCommand(CLI::App& app) {
  auto f = std::make_shared<LinearizeFlags>();
  CLI::App* c = app.add_subcommand(
      "linearize",
      "MuJoCo's linearisation of a model about its operating point (qpos0 or --keyframe, refined to the\n"
      "nearest equilibrium; zero velocity): continuous A_c, B_c by\n"
      "central differences of mj_forward, the discrete map of one control period as MuJoCo steps it, the\n"
      "ZOH of (A_c, B_c) and forward Euler, compared with the paper's equations evaluated from the\n"
      "physical parameters read out of the model.");
  c->add_option("--model", f->model, "MJCF file (default models/PLANT.xml)");
  c->add_option("--plant", f->plant, "shipped model to use when --model is not given")
      ->check(CLI::IsMember(PlantNames()))
      ->capture_default_str();
  c->add_option("--joints", f->joints, "joints carrying the state, in order (default: all, in model order)")
      ->delimiter(',');
  c->add_option("--actuators", f->actuators, "actuators receiving the input (default: all, in model order)")
      ->delimiter(',');
  c->add_option("--dt", f->dt, "control period in seconds (a whole number of timesteps)")->capture_default_str();
  c->add_option("--eps", f->eps, "central-difference step")->capture_default_str();
  c->add_option("--keyframe", f->keyframe,
                "keyframe whose qpos/ctrl is the reference (default qpos0, zero ctrl); refined to the nearest "
                "equilibrium");
  c->add_option("--out", f->out, "JSON output (default runs/linearize-MODEL.json)");
  c->add_flag("--quiet", f->quiet, "print nothing on success");
  return {c, [f] { return DoLinearize(*f); }};
}

}  // namespace epinet
