#include "epinet/setup/config_keys.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "epinet/core/io.h"
#include "epinet/core/strict.h"

namespace epinet {
namespace {

[[noreturn]] void Fail(const std::string& msg) { throw ConfigError(msg); }

double GetNumber(const json& j, const std::string& key) {
  if (!j.is_number()) Fail("config key \"" + key + "\" must be a number, got " + j.dump());
  const double v = j.get<double>();
  if (!std::isfinite(v)) Fail("config key \"" + key + "\" must be finite, got " + j.dump());
  return v;
}

long long GetInteger(const json& j, const std::string& key) {
  if (j.is_number_unsigned() && j.get<unsigned long long>() > 9000000000000000000ULL)
    Fail("config key \"" + key + "\" is out of range, got " + j.dump());
  if (j.is_number_integer()) return j.get<long long>();
  if (j.is_number_float()) {
    const double v = j.get<double>();
    if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 9e15) return static_cast<long long>(v);
  }
  Fail("config key \"" + key + "\" must be an integer, got " + j.dump());
}

// An integer key range-checked before it is narrowed to int (1e12 must not wrap around).
int GetInt(const json& j, const std::string& key, long long lo, long long hi) {
  const long long v = GetInteger(j, key);
  if (v < lo || v > hi)
    Fail("config key \"" + key + "\" must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + j.dump());
  return static_cast<int>(v);
}

std::string GetString(const json& j, const std::string& key) {
  if (!j.is_string()) Fail("config key \"" + key + "\" must be a string, got " + j.dump());
  if (j.get<std::string>().empty()) Fail("config key \"" + key + "\" must not be an empty string");
  return j.get<std::string>();
}

// Unknown keys of an object value, named with the known ones.
void CheckKeys(const json& obj, const std::string& where, const std::set<std::string>& allowed) {
  if (!obj.is_object()) Fail(where + " must be a JSON object");
  for (const auto& [k, v] : obj.items()) {
    (void)v;
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail("unknown config key \"" + (where == "config" ? k : where + "." + k) + "\" (known: " + list + ")");
    }
  }
}

std::vector<std::string> Names(const json& j, const char* key) {
  if (!j.is_array()) Fail(std::string("config key \"") + key + "\" must be an array of names");
  std::vector<std::string> out;
  for (const auto& v : j) out.push_back(GetString(v, key));
  return out;
}

// A scalar or an array of non-negative numbers.
std::vector<double> Weights(const json& v, const std::string& key) {
  std::vector<double> dst;
  if (v.is_array()) {
    if (v.empty()) Fail("config key \"" + key + "\" must not be an empty array");
    for (const auto& x : v) dst.push_back(GetNumber(x, key));
  } else {
    dst.push_back(GetNumber(v, key));
  }
  for (double x : dst)
    if (!(x >= 0)) Fail("config key \"" + key + "\" must be non-negative");
  return dst;
}

// Range-checked reals; the message names the key and the value as written.
double NonNegative(const json& v, const std::string& key) {
  const double x = GetNumber(v, key);
  if (!(x >= 0)) Fail("config key \"" + key + "\" must be non-negative, got " + v.dump());
  return x;
}

double Positive(const json& v, const std::string& key) {
  const double x = GetNumber(v, key);
  if (!(x > 0)) Fail("config key \"" + key + "\" must be positive, got " + v.dump());
  return x;
}

// A real in (lo, hi] (`closed_lo`: [lo, hi]; `open_hi`: hi excluded).
double Within(const json& v, const std::string& key, double lo, double hi, bool closed_lo, bool open_hi) {
  const double x = GetNumber(v, key);
  if (!((closed_lo ? x >= lo : x > lo) && (open_hi ? x < hi : x <= hi)))
    Fail("config key \"" + key + "\" must lie in " + (closed_lo ? "[" : "(") + CsvNumber(lo) + ", " + CsvNumber(hi) +
         (open_hi ? ")" : "]") + ", got " + v.dump());
  return x;
}

int BoundedInt(const json& v, const char* key, long long lo) {
  const long long x = GetInteger(v, key);
  if (x < lo || x > 10000000)
    Fail(std::string("config key \"") + key + "\" must be an integer ≥ " + std::to_string(lo) + ", got " + std::to_string(x));
  return static_cast<int>(x);
}

template <class Parse>
auto Named(const std::string& key, Parse parse) {
  try {
    return parse();
  } catch (const ConfigError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    Fail("config key \"" + key + "\": " + e.what());
  }
}

void ReadW0(const json& w, Config& c) {
  Settings& s = c.values;
  if (w.is_string()) {
    const std::string name = w.get<std::string>();
    if (name == "zero") s.W0 = InitialPolicy::kZero;
    else if (name == "nominal") s.W0 = InitialPolicy::kNominal;
    else if (name == "paper") s.W0 = InitialPolicy::kPaper;
    else if (name == "default") c.given.erase("W0");
    else Fail("config key \"W0\" must be \"zero\", \"nominal\", \"paper\" or a matrix, got \"" + name + "\"");
  } else if (w.is_array()) {
    s.W0_matrix = Named("W0", [&] { return MatrixFromJson(w); });
    s.W0 = InitialPolicy::kMatrix;
  } else {
    Fail("config key \"W0\" must be a string or an array of rows, got " + w.dump());
  }
}

void ReadLesion(const json& l, Config& c) {
  if (l.is_null()) {
    c.values.lesion.reset();
    return;
  }
  CheckKeys(l, "lesion", {"units", "at"});
  LesionSchedule ls;
  if (!l.contains("units") || !l["units"].is_array()) Fail("config key \"lesion.units\" must be an array of unit indices");
  for (const auto& u : l["units"]) ls.units.push_back(GetInt(u, "lesion.units", 0, 1000000));
  if (l.contains("at")) {
    const json& at = l["at"];
    if (at.is_string()) {
      if (at.get<std::string>() != "converged")
        Fail("config key \"lesion.at\" must be an episode index or \"converged\", got " + at.dump());
      ls.after_convergence = true;
    } else {
      ls.at_episode = GetInt(at, "lesion.at", 0, 1000000);
    }
  }
  c.values.lesion = ls;
}

json WriteLesion(const Settings& s) { return LesionJson(s.lesion); }

// The table. Reads check what a value can be on its own; ranges that depend on other keys (T ≥ p,
// gamma0 ≤ gamma, W0's shape) are checked once resolved (CheckCommonSettings and the plants).
const std::vector<ConfigKey> kKeys = {
    {"plant", "the plant: a registered plant's name (epinet learn --help lists them)", "pointmass",
     [](const json& v, Config& c) { c.values.plant = GetString(v, "plant"); },
     [](const Settings& s) { return json(s.plant); }},
    {"backend", "where the plant is simulated: linear (the paper's Euler model) | mujoco", "linear",
     [](const json& v, Config& c) { c.values.backend = ParseBackendKind(GetString(v, "backend")); },
     [](const Settings& s) { return json(ToString(s.backend)); }},
    {"n", "network units, in [1, 200]", "10",
     [](const json& v, Config& c) {
       const long long n = GetInteger(v, "n");
       if (n < 1 || n > 200) Fail("config key \"n\" must lie in [1, 200], got " + std::to_string(n));
       c.values.n = static_cast<int>(n);
     },
     [](const Settings& s) { return json(s.n); }},
    {"dt", "control period (s)", "0.1", [](const json& v, Config& c) { c.values.dt = Positive(v, "dt"); },
     [](const Settings& s) { return json(s.dt); }},
    {"gamma", "discount, in (0, 1]", "0.99", [](const json& v, Config& c) { c.values.gamma = Within(v, "gamma", 0, 1, false, false); },
     [](const Settings& s) { return json(s.gamma); }},
    {"T", "episode length (samples per regression), at least p", "per plant",
     [](const json& v, Config& c) {
       const long long T = GetInteger(v, "T");
       if (T < 1 || T > 10000000) Fail("config key \"T\" must be a positive episode length, got " + std::to_string(T));
       c.values.T = static_cast<int>(T);
     },
     [](const Settings& s) { return json(s.T); }},
    {"sigma2", "exploration variance", "per plant",
     [](const json& v, Config& c) { c.values.sigma2 = NonNegative(v, "sigma2"); },
     [](const Settings& s) { return json(s.sigma2); }},
    {"seed", "random seed (b, exploration noise, initial states)", "1",
     [](const json& v, Config& c) {
       const long long seed = GetInteger(v, "seed");
       if (seed < 0) Fail("config key \"seed\" must be non-negative");
       c.values.seed = static_cast<std::uint64_t>(seed);
     },
     [](const Settings& s) { return json(s.seed); }},
    {"tol", "stop rule: |H_k - H_k-1|_F <= tol |H_k|_F", "per plant",
     [](const json& v, Config& c) { c.values.tol = Positive(v, "tol"); },
     [](const Settings& s) { return json(s.tol); }},
    {"max_iter", "episodes at most", "50",
     [](const json& v, Config& c) {
       const long long it = GetInteger(v, "max_iter");
       if (it < 1 || it > 1000000) Fail("config key \"max_iter\" must be a positive integer");
       c.values.max_iter = static_cast<int>(it);
     },
     [](const Settings& s) { return json(s.max_iter); }},
    {"W0", "initial policy: \"zero\" | \"nominal\" | \"paper\" | an n x n' matrix", "per plant", ReadW0,
     [](const Settings& s) {
       return s.W0 == InitialPolicy::kMatrix ? MatrixToJson(s.W0_matrix) : json(ToString(s.W0));
     }},
    {"lesion", "lesioned units {units: [...], at: k | \"converged\"}", "none", ReadLesion, WriteLesion, true, true},
    {"solver", "least squares: auto | qr | colpiv_qr | csne | cholqr2 | normal | mixed", "auto",
     [](const json& v, Config& c) {
       c.values.solver = Named("solver", [&] { return ParseLstsqSolver(GetString(v, "solver")); });
     },
     [](const Settings& s) { return json(ToString(s.solver)); }},
    {"divergence_bound", "|Omega| beyond this ends a run as diverged", "1e8",
     [](const json& v, Config& c) { c.values.divergence_bound = Positive(v, "divergence_bound"); },
     [](const Settings& s) { return json(s.divergence_bound); }},
    {"theta0_max", "initial angles theta0 ~ U(-theta0_max, theta0_max) (deg)", "per plant",
     [](const json& v, Config& c) { c.values.theta0_max_deg = Within(v, "theta0_max", 0, 180, true, true); },
     [](const Settings& s) { return json(s.theta0_max_deg); }, false},
    {"physics.lambda_v", "velocity damping rate (1/s)", "0.25",
     [](const json& v, Config& c) { c.values.pointmass.lambda_v = NonNegative(v, "physics.lambda_v"); },
     [](const Settings& s) { return json(s.pointmass.lambda_v); }, false},
    {"physics.mass", "moving mass (kg)", "1",
     [](const json& v, Config& c) { c.values.pointmass.mass = Positive(v, "physics.mass"); },
     [](const Settings& s) { return json(s.pointmass.mass); }, false},
    {"physics.mp", "pole mass (kg)", "0.2",
     [](const json& v, Config& c) { c.values.cartpole.mp = Positive(v, "physics.mp"); },
     [](const Settings& s) { return json(s.cartpole.mp); }, false},
    {"physics.l", "pivot to pole centre of mass (m)", "0.3",
     [](const json& v, Config& c) { c.values.cartpole.l = Positive(v, "physics.l"); },
     [](const Settings& s) { return json(s.cartpole.l); }, false},
    {"physics.I", "pole inertia about its centre of mass (kg m^2)", "0.006",
     [](const json& v, Config& c) { c.values.cartpole.I = NonNegative(v, "physics.I"); },
     [](const Settings& s) { return json(s.cartpole.I); }, false},
    {"physics.M", "cart mass (kg)", "0.5",
     [](const json& v, Config& c) { c.values.cartpole.M = Positive(v, "physics.M"); },
     [](const Settings& s) { return json(s.cartpole.M); }, false},
    {"physics.bf", "cart friction (N s/m)", "0.1",
     [](const json& v, Config& c) { c.values.cartpole.bf = NonNegative(v, "physics.bf"); },
     [](const Settings& s) { return json(s.cartpole.bf); }, false},
    {"physics.g", "gravity (m/s^2)", "9.8",
     [](const json& v, Config& c) { c.values.cartpole.g = NonNegative(v, "physics.g"); },
     [](const Settings& s) { return json(s.cartpole.g); }, false},
    {"target", "target position p_T, [x, y] (m)", "[1, 0]",
     [](const json& t, Config& c) {
       if (!t.is_array() || t.size() != 2) Fail("config key \"target\" must be an array of 2 numbers");
       c.values.target = {GetNumber(t[0], "target"), GetNumber(t[1], "target")};
     },
     [](const Settings& s) { return json{s.target(0), s.target(1)}; }, false},
    {"model", "MJCF file (null: the plant's shipped model)", "the plant's shipped model",
     [](const json& v, Config& c) {
       if (v.is_null()) {  // config.json records the shipped model so
         c.values.model.clear();
         c.given.erase("model");
       } else {
         c.values.model = GetString(v, "model");
       }
     },
     [](const Settings& s) { return s.model.empty() ? json(nullptr) : json(s.model); }, false, true},
    {"joints", "mapped MuJoCo joints, in order", "the plant's",
     [](const json& v, Config& c) { c.values.joints = Names(v, "joints"); },
     [](const Settings& s) { return json(s.joints); }, false},
    {"actuators", "mapped MuJoCo actuators, in order", "all, in model order",
     [](const json& v, Config& c) { c.values.actuators = Names(v, "actuators"); },
     [](const Settings& s) { return json(s.actuators); }, false},
    {"fall_angle", "a mapped hinge beyond this ends a run as fell (deg)", "90",
     [](const json& v, Config& c) { c.values.fall_angle_deg = Positive(v, "fall_angle"); },
     [](const Settings& s) { return json(s.fall_angle_deg); }, false},
    {"keyframe", "the keyframe whose qpos/ctrl is the operating pose (\"\" = qpos0)", "\"\"",
     [](const json& v, Config& c) {  // "" = none (config.json records it so)
       if (!v.is_string()) Fail("config key \"keyframe\" must be a string, got " + v.dump());
       c.values.keyframe = v.get<std::string>();
     },
     [](const Settings& s) { return json(s.keyframe); }, false},
    {"cost.qpos", "weights of Q on the mapped qpos (scalar or one per joint)", "per joint type",
     [](const json& v, Config& c) { c.values.cost_qpos = Weights(v, "cost.qpos"); },
     [](const Settings& s) { return json(s.cost_qpos); }, false},
    {"cost.qvel", "weights of Q on the mapped qvel (scalar or one per joint)", "per joint type",
     [](const json& v, Config& c) { c.values.cost_qvel = Weights(v, "cost.qvel"); },
     [](const Settings& s) { return json(s.cost_qvel); }, false},
    {"cost.x", "weights of Q on the network's x (scalar or one per unit)", "2",
     [](const json& v, Config& c) { c.values.cost_x = Weights(v, "cost.x"); },
     [](const Settings& s) { return json(s.cost_x); }, false},
    {"cost.u", "weights of R (scalar or one per unit, positive)", "2",
     [](const json& v, Config& c) { c.values.cost_u = Weights(v, "cost.u"); },
     [](const Settings& s) { return json(s.cost_u); }, false},
    {"initial_spread", "half-width of the initial pose spread per mapped joint (rad / m)", "per joint type",
     [](const json& v, Config& c) { c.values.initial_spread = Weights(v, "initial_spread"); },
     [](const Settings& s) { return json(s.initial_spread); }, false},
    {"strategy", "learner: paper (Algorithm 1) | anneal (discount annealing) | reuse (off-policy sample reuse)",
     "per plant",
     [](const json& v, Config& c) {
       c.values.strategy.kind = Named("strategy", [&] { return ParseStrategy(GetString(v, "strategy")); });
     },
     [](const Settings& s) { return json(ToString(s.strategy.kind)); }},
    {"recover", "fall back to annealing when the data show the policy became inadmissible", "on for anneal",
     [](const json& v, Config& c) {
       if (v.is_null()) c.values.strategy.recover.reset();
       else if (v.is_boolean()) c.values.strategy.recover = v.get<bool>();
       else Fail("config key \"recover\" must be true, false or null, got " + v.dump());
     },
     [](const Settings& s) { return s.strategy.recover ? json(*s.strategy.recover) : json(nullptr); }, true, true},
    {"rollout_length", "anneal: longest rollout, at least 2", "20",
     [](const json& v, Config& c) { c.values.strategy.anneal.rollout_length = BoundedInt(v, "rollout_length", 2); },
     [](const Settings& s) { return json(s.strategy.anneal.rollout_length); }},
    {"gamma0", "anneal: first discount (0 = from data)", "0",
     [](const json& v, Config& c) { c.values.strategy.anneal.gamma0 = GetNumber(v, "gamma0"); },
     [](const Settings& s) { return json(s.strategy.anneal.gamma0); }},
    {"batch", "reuse: episodes before the first regression", "1",
     [](const json& v, Config& c) { c.values.strategy.reuse.batch = BoundedInt(v, "batch", 1); },
     [](const Settings& s) { return json(s.strategy.reuse.batch); }},
    {"episode_length", "reuse: steps per episode (0 = T)", "0",
     [](const json& v, Config& c) { c.values.strategy.reuse.episode_length = BoundedInt(v, "episode_length", 0); },
     [](const Settings& s) { return json(s.strategy.reuse.episode_length); }},
};

// "physics" of "physics.mp"; "" for a top-level key.
std::string GroupOf(const std::string& name) {
  const size_t dot = name.find('.');
  return dot == std::string::npos ? std::string() : name.substr(0, dot);
}

std::set<std::string> GroupMembers(const std::string& group) {
  std::set<std::string> out;
  for (const ConfigKey& k : kKeys)
    if (GroupOf(k.name) == group) out.insert(std::string(k.name).substr(group.size() + 1));
  return out;
}

}  // namespace

const std::vector<ConfigKey>& ConfigKeyTable() { return kKeys; }

json LesionJson(const std::optional<LesionSchedule>& lesion) {
  if (!lesion) return nullptr;
  json l;
  l["units"] = lesion->units;
  l["at"] = lesion->after_convergence ? json("converged") : json(lesion->at_episode);
  return l;
}

const ConfigKey* FindConfigKey(const std::string& name) {
  for (const ConfigKey& k : kKeys)
    if (name == k.name) return &k;
  return nullptr;
}

const std::vector<std::string>& ConfigKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    for (const ConfigKey& k : kKeys) {
      const std::string g = GroupOf(k.name), top = g.empty() ? std::string(k.name) : g;
      if (std::find(out.begin(), out.end(), top) == out.end()) out.push_back(top);
    }
    return out;
  }();
  return keys;
}

std::set<std::string> AlwaysUsedKeys() {
  std::set<std::string> out;
  for (const ConfigKey& k : kKeys)
    if (k.always) out.insert(k.name);
  return out;
}

Config& Config::Set(const std::string& key, const json& value) {
  const ConfigKey* k = FindConfigKey(key);
  if (!k) {
    const std::set<std::string> members = GroupMembers(key);
    if (members.empty()) {
      std::vector<std::string> names;
      for (const ConfigKey& row : kKeys) names.push_back(row.name);
      const std::string near = ClosestName(key, names);
      Fail("unknown config key \"" + key + "\"" + (near.empty() ? "" : " (did you mean \"" + near + "\"?)"));
    }
    if (value.is_null()) {  // config.json writes an object key no run of this plant uses so
      for (const std::string& m : members) Set(key + "." + m, value);
      return *this;
    }
    CheckKeys(value, key, members);
    for (const auto& [sub, v] : value.items()) Set(key + "." + sub, v);
    return *this;
  }
  if (value.is_null() && !k->null_is_value) {
    // null stands for "not used by this run" (config.json writes the keys of other plants and
    // backends so): a key every run uses cannot be null, and one the resolved run uses is
    // refused by Resolve (null_keys).
    if (k->always) Fail("config key \"" + key + "\" must not be null (it is used by every run)");
    null_keys.insert(key);
    return *this;
  }
  null_keys.erase(key);
  given.insert(key);
  k->read(value, *this);
  return *this;
}

void ApplySetArgument(Config& c, const std::string& argument) {
  const size_t eq = argument.find('=');
  if (eq == std::string::npos || eq == 0)
    Fail("--set \"" + argument + "\" must be KEY=VALUE (e.g. --set n=6, --set physics.mp=0.3)");
  const std::string key = argument.substr(0, eq), text = argument.substr(eq + 1);
  try {
    // JSON where the text is JSON (2, 1e-3, true, [1, 2], {"units": [0]}, "quoted"), else the
    // text itself as a string (--set plant=cartpole).
    const json value = json::accept(text) ? ParseJsonText(text, "--set " + key) : json(text);
    if (value.is_null()) Fail("config key \"" + key + "\" must not be null (leave the key out for its default)");
    c.Set(key, value);
  } catch (const ConfigError& e) {
    throw ConfigError("--set " + argument + ": " + e.what());
  }
}

Config ConfigFromJson(const json& j, Config c) {
  CheckKeys(j, "config", {ConfigKeys().begin(), ConfigKeys().end()});
  // In table order, so that the first of several errors is always the same one.
  for (const std::string& top : ConfigKeys())
    if (j.contains(top)) c.Set(top, j[top]);
  return c;
}

Config ConfigFromFile(const std::string& path, Config base) {
  if (path.empty()) Fail("the config file name must not be empty");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) Fail("cannot read config file " + path + " (no such regular file)");
  const json j = ReadJsonFile(path);  // names the file, line and key of a syntax or range error
  try {
    return ConfigFromJson(j, base);  // its messages match the Python module's, key named
  } catch (const ConfigError& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

json SettingsToJson(const Settings& s) {
  json j = json::object();
  for (const std::string& top : ConfigKeys()) j[top] = nullptr;
  for (const ConfigKey& k : kKeys) {
    if (!k.always && !s.used.count(k.name)) continue;
    const std::string g = GroupOf(k.name);
    if (g.empty()) {
      j[k.name] = k.write(s);
    } else {
      if (j[g].is_null()) j[g] = json::object();
      j[g][std::string(k.name).substr(g.size() + 1)] = k.write(s);
    }
  }
  return j;
}

std::string ConfigKeysHelp() {
  std::string out;
  for (const ConfigKey& k : kKeys)
    out += (out.empty() ? "" : "; ") + std::string(k.name) + " (" + k.help + "; default " + k.default_text + ")";
  return out;
}

}  // namespace epinet
