// Subcommands of the `epinet` command line. Each Add*Command registers its flags on `app` and
// returns the function that runs it once parsed; the run function throws ConfigError for bad
// input (exit 2) and returns the exit status otherwise.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace epinet {

struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Subcommand AddLearnCommand(CLI::App& app);      // learn_command.cc
Subcommand AddReproduceCommand(CLI::App& app);  // reproduce_command.cc
Subcommand AddMergeCommand(CLI::App& app);      // reproduce_command.cc
Subcommand AddSweepCommand(CLI::App& app);      // sweep_command.cc
Subcommand AddLinearizeCommand(CLI::App& app);  // mujoco_commands.cc
Subcommand AddGapCommand(CLI::App& app);        // mujoco_commands.cc
Subcommand AddRoaCommand(CLI::App& app);        // mujoco_commands.cc
Subcommand AddDemoCommand(CLI::App& app);       // demo_command.cc

#ifdef EPINET_WITH_RENDER
Subcommand AddRenderCommand(CLI::App& app);  // render_command.cc (EPINET_RENDER)
#endif

// Help texts made from the registries (cli.cc): the plants with their descriptions, and the
// config keys with their defaults and each plant's dependent defaults.
std::string PlantChoicesHelp();
std::string ConfigHelp();

// --set KEY=VALUE (repeatable) on a subcommand that takes a config, and its application on top
// of the config, in order (config_keys.h, ApplySetArgument).  @throws ConfigError.
void AddSetOption(CLI::App* app, std::vector<std::string>& sets);
struct Config;
void ApplySetArguments(Config& config, const std::vector<std::string>& sets);

// " (default D)" of a config key, from the key table.
std::string KeyDefault(const char* key);

}  // namespace epinet
