// Subcommands of the `epinet` command line. Each Add*Command registers its flags on `app` and
// returns the function that runs it once parsed; the run function throws ConfigError for bad
// input (exit 2) and returns the exit status otherwise.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace epinet {

struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Subcommand AddLearnCommand(CLI::App& app);      // cli_learn.cc
Subcommand AddReproduceCommand(CLI::App& app);  // cli_reproduce.cc
Subcommand AddMergeCommand(CLI::App& app);      // cli_reproduce.cc
Subcommand AddSweepCommand(CLI::App& app);      // sweep_command.cc
Subcommand AddLinearizeCommand(CLI::App& app);  // cli_mujoco.cc
Subcommand AddGapCommand(CLI::App& app);        // cli_mujoco.cc
Subcommand AddDemoCommand(CLI::App& app);       // demo_command.cc

#ifdef EPINET_WITH_RENDER
Subcommand AddRenderCommand(CLI::App& app);  // cli_render.cc (EPINET_RENDER)
#endif

}  // namespace epinet
