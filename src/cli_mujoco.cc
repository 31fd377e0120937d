// `epinet linearize` and `epinet gap`: the MuJoCo side of the study.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli_commands.h"
#include "config.h"
#include "io.h"
#include "learn_job.h"
#include "mujoco_linearize_job.h"
#include "mujoco_model.h"

namespace epinet {
namespace {

struct LinearizeFlags {
  std::string model, plant = "cartpole", out;
  std::vector<std::string> joints, actuators;
  double dt = 0.1, eps = kLinearizeEps;
  bool quiet = false;
};

// @throws ConfigError if `path`'s directory cannot be created or written.
void CheckWritableFile(const std::string& path) {
  namespace fs = std::filesystem;
  fs::path p = fs::absolute(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) throw ConfigError("output " + path + " is a directory, expected a file name");
  CheckWritableOutput(p.parent_path().string());
}

int DoLinearize(const LinearizeFlags& f) {
  RouteMujocoWarningsToStderr();
  const std::string model = f.model.empty() ? DefaultModelPath(f.plant) : f.model;
  const std::string stem = std::filesystem::path(model).stem().string();
  const std::string out = f.out.empty() ? "runs/linearize-" + stem + ".json" : f.out;
  CheckWritableFile(out);
  const LinearizeReport r = RunLinearize(model, f.joints, f.actuators, f.dt, f.eps);
  EnsureDirectory(std::filesystem::absolute(out).parent_path().string());
  WriteFileAtomic(out, LinearizeReportJson(r).dump(2) + "\n");
  if (!f.quiet) std::cout << LinearizeReportTable(r) << "  output " << out << "\n";
  return 0;
}

}  // namespace

Subcommand AddLinearizeCommand(CLI::App& app) {
  auto f = std::make_shared<LinearizeFlags>();
  CLI::App* c = app.add_subcommand(
      "linearize",
      "MuJoCo's linearisation of a model about qpos0 (zero velocity, zero control): continuous A_c, B_c by\n"
      "central differences of mj_forward, the discrete map of one control period as MuJoCo steps it, the\n"
      "ZOH of (A_c, B_c) and forward Euler, compared with the paper's equations evaluated from the\n"
      "physical parameters read out of the model.");
  c->add_option("--model", f->model, "MJCF file (default models/PLANT.xml)");
  c->add_option("--plant", f->plant, "shipped model to use when --model is not given")
      ->check(CLI::IsMember({"pointmass", "cartpole"}));
  c->add_option("--joints", f->joints, "joints carrying the state, in order (default: all, in model order)")
      ->delimiter(',');
  c->add_option("--actuators", f->actuators, "actuators receiving the input (default: all, in model order)")
      ->delimiter(',');
  c->add_option("--dt", f->dt, "control period in seconds (a whole number of timesteps)")->capture_default_str();
  c->add_option("--eps", f->eps, "central-difference step")->capture_default_str();
  c->add_option("--out", f->out, "JSON output (default runs/linearize-MODEL.json)");
  c->add_flag("--quiet", f->quiet, "print nothing on success");
  return {c, [f] { return DoLinearize(*f); }};
}

}  // namespace epinet
