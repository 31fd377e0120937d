#include "epinet/core/version.h"
#include "epinet/cli/cli.h"

#include <iostream>
#include <string>
#include <vector>

#include "epinet/cli/commands.h"
#include "epinet/setup/settings.h"

namespace epinet {

int RunCli(int argc, char** argv) {
  CLI::App app{
      "epinet — episodically adapted network-based controllers (Mallik & Ching): a network of n\n"
      "integrating units drives a plant through a readout b, and its feedback u = W Omega is\n"
      "learned model-free by least-squares policy iteration."};
  app.name("epinet");
  app.require_subcommand(1);
  app.set_version_flag("--version", "epinet " + version() + " (" + git_commit() + ")");

  std::vector<Subcommand> commands;
  commands.push_back(AddLearnCommand(app));
  commands.push_back(AddLinearizeCommand(app));
  commands.push_back(AddGapCommand(app));
#ifdef EPINET_WITH_RENDER
  commands.push_back(AddRenderCommand(app));
#endif
  commands.push_back(AddReproduceCommand(app));
  commands.push_back(AddMergeCommand(app));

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
    return 2;
  }

  try {
    for (const Subcommand& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const ConfigError& e) {
    std::cerr << "epinet: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "epinet: failed: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace epinet
