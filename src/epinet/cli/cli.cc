#include "epinet/core/version.h"
#include "epinet/cli/cli.h"

#include <algorithm>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "epinet/cli/commands.h"
#include "epinet/core/strict.h"
#include "epinet/mujoco/model.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"

namespace epinet {

std::string PlantChoicesHelp() {
  std::string out;
  for (const PlantSpec* p : Plants())
    out += (out.empty() ? "" : " | ") + std::string(p->name()) + " (" + p->description() +
           (p->takes_any_model() ? "; the default when --model is given without a plant" : "") + ")";
  return out;
}

std::string ConfigHelp() {
  std::string plants;
  for (const PlantSpec* p : Plants()) plants += (plants.empty() ? "" : "; ") + std::string(p->name()) + ": " + p->DefaultsHelp();
  return "JSON config; every key optional, defaults = the paper's values. Keys: " + ConfigKeysHelp() +
         ". Defaults per plant: " + plants;
}

void AddSetOption(CLI::App* app, std::vector<std::string>& sets) {
  app->add_option("--set", sets,
                  "KEY=VALUE: set one config key (dotted inside an object: physics.mp, cost.qpos), VALUE as JSON "
                  "(6, 1e-3, true, [1, 2]) or else as text (plant=cartpole); repeatable, applied in order after "
                  "--config and before the other flags, checked as the same key of a config file (default: none)")
      ->allow_extra_args(false)
      ->type_name("KEY=VALUE");
}

void ApplySetArguments(Config& config, const std::vector<std::string>& sets) {
  for (const std::string& a : sets) ApplySetArgument(config, a);
}

std::string KeyDefault(const char* key) {
  const ConfigKey* k = FindConfigKey(key);
  return k ? std::string(" (default ") + k->default_text + ")" : std::string();
}

namespace {

// A flag the subcommand does not have, with the nearest one it has, or for a config key's name
// the --set that sets it; "" when every flag is known. CLI11's own message ("The following
// arguments were not expected: 6 --n") names neither.
std::string UnknownFlag(CLI::App& sub, int argc, char** argv) {
  std::vector<std::string> names;
  for (const CLI::Option* o : sub.get_options())
    for (const std::string& n : o->get_lnames()) names.push_back("--" + n);
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") break;  // positionals follow
    if (a.rfind("--", 0) != 0 || a.size() < 3) continue;
    const std::string name = a.substr(0, a.find('='));
    if (std::find(names.begin(), names.end(), name) != names.end()) continue;
    std::string hint;
    std::string key = name.substr(2);
    std::replace(key.begin(), key.end(), '-', '_');
    if (sub.get_option_no_throw("--set") && (FindConfigKey(key) || std::find(ConfigKeys().begin(), ConfigKeys().end(), key) != ConfigKeys().end()))
      hint = " (config keys are set with --set " + key + "=VALUE)";
    else if (const std::string near = ClosestName(name, names); !near.empty())
      hint = " (did you mean \"" + near + "\"?)";
    return "unknown option \"" + name + "\" of epinet " + sub.get_name() + hint + "; run 'epinet " + sub.get_name() +
           " --help'";
  }
  return "";
}

// Every option that takes a value is checked the same way, before CLI11 converts it: no empty
// strings (an empty --out or --seed must not mean "the default"), and numbers strictly — the
// whole text a number, integers within 64 bits (CLI11 itself refuses narrowing to int), reals
// finite. Range checks specific to a flag follow in the subcommands.
void AddStrictChecks(CLI::App* app) {
  for (CLI::Option* o : app->get_options()) {
    if (o->get_type_size() == 0) continue;  // a flag without a value
    const std::string flag = o->get_name();
    const std::string type = o->get_type_name();
    const bool integer = type.rfind("INT", 0) == 0 || type.rfind("UINT", 0) == 0;
    const bool real = type.rfind("FLOAT", 0) == 0;
    o->check(CLI::Validator(
        [flag, integer, real](std::string& v) -> std::string {
          try {
            if (v.empty()) return "must not be an empty string";
            if (integer) ParseInteger(v, flag, -9223372036854775807LL, 9223372036854775807LL);
            if (real) ParseReal(v, flag);
          } catch (const ConfigError& e) {
            const std::string m = e.what();
            return m.rfind(flag + " ", 0) == 0 ? m.substr(flag.size() + 1) : m;
          }
          return std::string();
        },
        "", "strict"));
  }
  for (CLI::App* sub : app->get_subcommands({})) AddStrictChecks(sub);
}

// CLI11 drops empty items of comma-separated values ("1,,2" becomes 1, 2; "," nothing), so
// lists are checked on the raw arguments: for every option with a delimiter, the message for
// its first value with an empty item, or "".
std::string EmptyListItem(CLI::App& app, int argc, char** argv) {
  if (argc < 2) return "";
  CLI::App* sub = nullptr;
  try {
    sub = app.get_subcommand(argv[1]);
  } catch (const CLI::OptionNotFound&) {
    return "";
  }
  for (int i = 2; i < argc; ++i) {
    std::string name = argv[i], value;
    if (name.rfind("--", 0) != 0) continue;
    const size_t eq = name.find('=');
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name.erase(eq);
    } else if (i + 1 < argc) {
      value = argv[i + 1];
    } else {
      continue;
    }
    const CLI::Option* o = sub->get_option_no_throw(name);
    if (!o || o->get_delimiter() == '\0') continue;
    const char d = o->get_delimiter();
    const std::string dd(2, d);
    if (value.empty() || value.front() == d || value.back() == d || value.find(dd) != std::string::npos)
      return name + " has an empty item in \"" + value + "\"";
  }
  return "";
}

}  // namespace

int RunCli(int argc, char** argv) {
  CLI::App app{
      "epinet — episodically adapted network-based controllers (Mallik & Ching): a network of n\n"
      "integrating units drives a plant through a readout b, and its feedback u = W Omega is\n"
      "learned model-free by least-squares policy iteration."};
  app.name("epinet");
  app.require_subcommand(1);
  app.set_version_flag("--version", "epinet " + version() + " (" + git_commit() + ")");

  std::vector<Subcommand> commands;
  commands.push_back(AddDemoCommand(app));
  commands.push_back(AddLearnCommand(app));
  commands.push_back(AddLinearizeCommand(app));
  commands.push_back(AddGapCommand(app));
  commands.push_back(AddRoaCommand(app));
#ifdef EPINET_WITH_RENDER
  commands.push_back(AddRenderCommand(app));
#endif
  commands.push_back(AddReproduceCommand(app));
  commands.push_back(AddSweepCommand(app));
  commands.push_back(AddMergeCommand(app));

  AddStrictChecks(&app);
  if (argc >= 2 && argv[1][0] == '-') {
    const std::string a = argv[1];
    if (a != "-h" && a != "--help" && a != "--help-all" && a != "--version") {
      std::cerr << "epinet: error: unknown option \"" << a << "\" before the subcommand (run 'epinet --help')\n";
      return kExitBadInput;
    }
  }
  if (argc >= 2 && argv[1][0] != '-') {
    std::vector<std::string> names;
    for (const Subcommand& c : commands) names.push_back(c.app->get_name());
    const std::string word = argv[1];
    if (std::find(names.begin(), names.end(), word) == names.end()) {
      const std::string near = ClosestName(word, names);
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      std::cerr << "epinet: error: unknown subcommand \"" << word << "\""
                << (near.empty() ? "" : " (did you mean \"" + near + "\"?)") << "; subcommands: " << list << "\n";
      return kExitBadInput;
    }
  }
  CLI::App* sub = nullptr;
  if (argc >= 2 && argv[1][0] != '-') sub = app.get_subcommand(argv[1]);  // known (checked above)
  if (sub) {
    if (const std::string bad = UnknownFlag(*sub, argc, argv); !bad.empty()) {
      std::cerr << "epinet: error: " << bad << "\n";
      return kExitBadInput;
    }
  }
  if (const std::string bad = EmptyListItem(app, argc, argv); !bad.empty()) {
    std::cerr << "epinet: error: " << bad << "\n";
    return kExitBadInput;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    for (char& ch : what)
      if (ch == '\n') ch = ' ';
    std::cerr << "epinet: error: " << what << " (run 'epinet " << (sub ? sub->get_name() + " " : std::string()) << "--help')\n";
    return kExitBadInput;
  }

  // MuJoCo's default handlers print to stdout and write MUJOCO_LOG.TXT into the working directory:
  // routed before any subcommand can load a model (resolving a config may), silent under --quiet.
  RouteMujocoWarningsToStderr();
  if (sub && sub->get_option_no_throw("--quiet") && sub->get_option("--quiet")->count() > 0) SetMujocoWarningsQuiet(true);
  try {
    for (const Subcommand& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const ConfigError& e) {
    std::string what = e.what();
    for (char& ch : what)
      if (ch == '\n') ch = ' ';
    std::cerr << "epinet: error: " << what << "\n";
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "epinet: failed: out of memory\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "epinet: failed: " << e.what() << "\n";
    return kExitFailure;
  }
  return kExitSuccess;
}

}  // namespace epinet
