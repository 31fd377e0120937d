// The one table of config keys: every key a run config may hold, how it is read (checked) into the
// settings, how config.json writes it, and what --help says about it and its default. Parsing,
// config.json, the command line's --config help and the Python module all go through it; adding
// a key is one row here (and its field in Settings, and its use where it matters).
#pragma once

#include <string>
#include <vector>

#include "epinet/setup/settings.h"

namespace epinet {

struct ConfigKey {
  const char* name;     // top-level ("gamma") or dotted inside an object key ("physics.mp")
  const char* help;     // what it is, its unit and choices (one phrase)
  const char* default_text;  // the default as --help states it
  // Reads a JSON value into the config (the key is already marked given; a read may unmark it,
  // as W0 "default" does).  @throws ConfigError naming the key.
  void (*read)(const json& value, Config& config);
  json (*write)(const Settings& s);  // its value in config.json
  // Used by every run (else only where the plant and backend say, Settings::used).
  bool always = true;
  bool null_is_value = false;  // null is a value of its own (lesion: none; recover, model: the default)
};

// Every key, in the order of --help and the README's table.
const std::vector<ConfigKey>& ConfigKeyTable();
// The row of `name` (dotted for object keys), or nullptr.
const ConfigKey* FindConfigKey(const std::string& name);
// Every top-level key of a config (an object key such as "physics" once), in table order.
const std::vector<std::string>& ConfigKeys();
// The keys every run uses (ConfigKey::always).
std::set<std::string> AlwaysUsedKeys();

// Parses a JSON config on top of `base`; every key is optional. null is "not used by this run"
// (config.json writes the keys of other plants and backends so): refused for a key every run
// uses, and by Resolve for one the resolved run uses, except where null is a value of its own.
// @throws ConfigError naming the offending key or value.
Config ConfigFromJson(const json& j, Config base = {});
// Reads and parses FILE.  @throws ConfigError if it is missing or malformed; a key's message
// begins with the file's name.
Config ConfigFromFile(const std::string& path, Config base = {});

// One `--set KEY=VALUE` on top of `c` (the command line applies them in order, after --config):
// KEY a config key, dotted for an entry of an object key (physics.mp, cost.qpos); VALUE JSON
// (6, 1e-3, true, [1, 2], {"units": [0], "at": 3}) or, where the text is not JSON, that text as a
// string (plant=cartpole). Checked as the same key of a config file; null is refused (leave the
// key out instead).  @throws ConfigError beginning with the argument.
void ApplySetArgument(Config& c, const std::string& argument);

// config.json: every key of ConfigKeys(), the resolved value where the run uses it, null where it
// belongs to another plant or backend, so that config.json fed back as --config gives the same
// settings and the same config.json.
json SettingsToJson(const Settings& s);

// The "lesion" key's value of a schedule (null for none).
json LesionJson(const std::optional<LesionSchedule>& lesion);

// "KEY (help; default D), ..." for the command line's --config help.
std::string ConfigKeysHelp();

}  // namespace epinet
