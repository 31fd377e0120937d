#include "cli.h"

#include <CLI/CLI.hpp>
#include <iostream>
#include <optional>
#include <string>

#include "config.h"
#include "learn_job.h"

namespace epinet {
namespace {

constexpr int kBadInput = 2;

struct LearnFlags {
  std::string plant, config, out, backend;
  std::optional<long long> seed;
  bool quiet = false;
};

Settings ResolveLearnSettings(const LearnFlags& f) {
  Settings s;
  if (!f.config.empty()) s = SettingsFromFile(f.config, s);
  if (!f.plant.empty()) s.plant = f.plant;
  if (!f.backend.empty()) s.backend = f.backend;
  if (f.seed) {
    if (*f.seed < 0) throw ConfigError("--seed must be non-negative");
    s.seed = static_cast<std::uint64_t>(*f.seed);
  }
  ResolveSettings(s);
  return s;
}

int DoLearn(const LearnFlags& f) {
  const Settings s = ResolveLearnSettings(f);
  const std::string out = f.out.empty() ? "runs/learn-" + s.plant + "-" + s.backend : f.out;
  CheckWritableOutput(out);
  const LearnReport rep = RunLearn(s);
  WriteLearnOutputs(out, rep);
  if (!f.quiet) std::cout << LearnSummary(rep) << "  output     " << out << "/\n";
  return 0;
}

}  // namespace

int RunCli(int argc, char** argv) {
  CLI::App app{
      "epinet — episodically adapted network-based controllers (Mallik & Ching) on the paper's\n"
      "linear plants: a network of n integrating units drives a plant through a readout b, and its\n"
      "feedback u = W Omega is learned model-free by least-squares policy iteration."};
  app.name("epinet");
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("epinet 0.1.0"));

  LearnFlags lf;
  CLI::App* learn = app.add_subcommand(
      "learn", "Learn W with Algorithm 1 and compare it with the known-model optimum W*.");
  learn->add_option("--plant", lf.plant, "pointmass | cartpole (overrides the config)")
      ->check(CLI::IsMember({"pointmass", "cartpole"}));
  learn->add_option("--config", lf.config,
                    "JSON config; every key optional, defaults = the paper's values. Keys: plant, "
                    "backend, n, dt, gamma, T, sigma2, seed, tol, max_iter, W0 (\"zero\" | \"nominal\" | "
                    "\"paper\" | matrix), lesion {units: [...], at: k | \"converged\"}, solver (qr | "
                    "colpiv_qr | normal), divergence_bound, theta0_max (deg), target, physics");
  learn->add_option("--seed", lf.seed, "random seed (b, exploration noise, initial states)");
  learn->add_option("--out", lf.out, "output directory (default runs/learn-PLANT-BACKEND)");
  learn->add_flag("--quiet", lf.quiet, "print nothing on success");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "epinet: error: " << e.what() << " (run 'epinet --help')\n";
    return kBadInput;
  }

  try {
    if (learn->parsed()) return DoLearn(lf);
  } catch (const ConfigError& e) {
    std::cerr << "epinet: error: " << e.what() << "\n";
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "epinet: failed: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace epinet
