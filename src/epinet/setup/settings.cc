#include "epinet/setup/settings.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "epinet/core/io.h"
#include "epinet/learning/quadratic_features.h"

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

}  // namespace

double MemoryLimitBytes() {
  if (const char* env = std::getenv("EPINET_MAX_MEMORY_GB"); env && *env) {
    char* end = nullptr;
    const double gb = std::strtod(env, &end);
    if (end == env || *end != '\0' || !(gb > 0) || !std::isfinite(gb))
      Fail(std::string("EPINET_MAX_MEMORY_GB must be a positive number of gigabytes, got \"") + env + "\"");
    return gb * 1e9;
  }
  return kDefaultMemoryLimitGB * 1e9;
}

int Settings::feature_count() const { return FeatureCount(state_dim() + n); }

const char* ToString(InitialPolicy w) {
  switch (w) {
    case InitialPolicy::kZero: return "zero";
    case InitialPolicy::kNominal: return "nominal";
    case InitialPolicy::kPaper: return "paper";
    case InitialPolicy::kMatrix: return "matrix";
  }
  return "unknown";
}

const std::vector<std::string>& ConfigKeys() {
  static const std::vector<std::string> keys = {
      "plant", "backend", "n", "dt", "gamma", "T", "sigma2", "seed", "tol", "max_iter", "W0",
      "lesion", "solver", "divergence_bound", "theta0_max", "physics", "target", "model", "joints",
      "actuators", "fall_angle", "keyframe", "cost", "initial_spread",
      // learner strategy (strategy.h)
      "strategy", "recover", "rollout_length", "gamma0", "batch", "episode_length"};
  return keys;
}

Config ConfigFromJson(const json& j_in, Config s) {
  CheckKeys(j_in, "config", {ConfigKeys().begin(), ConfigKeys().end()});
  // null is "not used by this run" (config.json writes the keys of other plants and backends so):
  // the key keeps its default. For "lesion" and "recover" null is a value of its own (none, the
  // strategy's default) and is parsed below.
  json j = j_in;
  for (const std::string& k : ConfigKeys())
    if (k != "lesion" && k != "recover" && j.contains(k) && j[k].is_null()) j.erase(k);
  if (j.contains("plant")) {
    s.plant = ParsePlantKind(GetString(j["plant"], "plant"));
    s.plant_set = true;
  }
  if (j.contains("backend")) {
    s.backend = ParseBackendKind(GetString(j["backend"], "backend"));
    s.backend_set = true;
  }
  if (j.contains("n")) {
    const long long n = GetInteger(j["n"], "n");
    if (n < 1 || n > 200) Fail("config key \"n\" must lie in [1, 200], got " + std::to_string(n));
    s.n = static_cast<int>(n);
  }
  if (j.contains("dt")) s.dt = GetNumber(j["dt"], "dt");
  if (j.contains("gamma")) s.gamma = GetNumber(j["gamma"], "gamma");
  if (j.contains("T")) {
    const long long T = GetInteger(j["T"], "T");
    if (T < 1 || T > 10000000) Fail("config key \"T\" must be a positive episode length, got " + std::to_string(T));
    s.T = static_cast<int>(T);
  }
  if (j.contains("sigma2")) s.sigma2 = GetNumber(j["sigma2"], "sigma2");
  if (j.contains("seed")) {
    const long long seed = GetInteger(j["seed"], "seed");
    if (seed < 0) Fail("config key \"seed\" must be non-negative");
    s.seed = static_cast<std::uint64_t>(seed);
  }
  if (j.contains("tol")) s.tol = GetNumber(j["tol"], "tol");
  if (j.contains("max_iter")) {
    const long long it = GetInteger(j["max_iter"], "max_iter");
    if (it < 1 || it > 1000000) Fail("config key \"max_iter\" must be a positive integer");
    s.max_iter = static_cast<int>(it);
  }
  if (j.contains("W0")) {
    const json& w = j["W0"];
    if (w.is_string()) {
      const std::string name = w.get<std::string>();
      if (name == "zero") s.W0 = InitialPolicy::kZero;
      else if (name == "nominal") s.W0 = InitialPolicy::kNominal;
      else if (name == "paper") s.W0 = InitialPolicy::kPaper;
      else if (name == "default") s.W0.reset();
      else Fail("config key \"W0\" must be \"zero\", \"nominal\", \"paper\" or a matrix, got \"" + name + "\"");
    } else if (w.is_array()) {
      try {
        s.W0_matrix = MatrixFromJson(w);
      } catch (const std::invalid_argument& e) {
        Fail(std::string("config key \"W0\": ") + e.what());
      }
      s.W0 = InitialPolicy::kMatrix;
    } else {
      Fail("config key \"W0\" must be a string or an array of rows, got " + w.dump());
    }
  }
  if (j.contains("lesion")) {
    const json& l = j["lesion"];
    if (l.is_null()) {
      s.lesion.reset();
    } else {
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
      s.lesion = ls;
    }
  }
  if (j.contains("solver")) {
    try {
      s.solver = ParseLstsqSolver(GetString(j["solver"], "solver"));
    } catch (const ConfigError&) {
      throw;
    } catch (const std::invalid_argument& e) {
      Fail(std::string("config key \"solver\": ") + e.what());
    }
  }
  if (j.contains("divergence_bound")) s.divergence_bound = GetNumber(j["divergence_bound"], "divergence_bound");
  if (j.contains("theta0_max")) s.theta0_max_deg = GetNumber(j["theta0_max"], "theta0_max");
  if (j.contains("model")) s.model = GetString(j["model"], "model");
  auto names = [&](const char* key, std::vector<std::string>& dst) {
    if (!j.contains(key)) return;
    if (!j[key].is_array()) Fail(std::string("config key \"") + key + "\" must be an array of names");
    dst.clear();
    for (const auto& v : j[key]) dst.push_back(GetString(v, key));
  };
  names("joints", s.joints);
  names("actuators", s.actuators);
  if (j.contains("fall_angle")) s.fall_angle_deg = GetNumber(j["fall_angle"], "fall_angle");
  if (j.contains("keyframe")) {  // "" = none (config.json records it so)
    if (!j["keyframe"].is_string()) Fail("config key \"keyframe\" must be a string, got " + j["keyframe"].dump());
    s.keyframe = j["keyframe"].get<std::string>();
  }
  // A scalar or an array of non-negative numbers.
  auto weights = [&](const json& v, const std::string& key, std::vector<double>& dst) {
    dst.clear();
    if (v.is_array()) {
      if (v.empty()) Fail("config key \"" + key + "\" must not be an empty array");
      for (const auto& x : v) dst.push_back(GetNumber(x, key));
    } else {
      dst.push_back(GetNumber(v, key));
    }
    for (double x : dst)
      if (!(x >= 0)) Fail("config key \"" + key + "\" must be non-negative");
  };
  if (j.contains("cost")) {
    const json& c = j["cost"];
    CheckKeys(c, "cost", {"qpos", "qvel", "x", "u"});
    if (c.contains("qpos")) weights(c["qpos"], "cost.qpos", s.cost_qpos);
    if (c.contains("qvel")) weights(c["qvel"], "cost.qvel", s.cost_qvel);
    if (c.contains("x")) weights(c["x"], "cost.x", s.cost_x);
    if (c.contains("u")) weights(c["u"], "cost.u", s.cost_u);
  }
  if (j.contains("initial_spread")) weights(j["initial_spread"], "initial_spread", s.initial_spread);
  if (j.contains("target")) {
    const json& t = j["target"];
    if (!t.is_array() || t.size() != 2) Fail("config key \"target\" must be an array of 2 numbers");
    s.target = {GetNumber(t[0], "target"), GetNumber(t[1], "target")};
  }
  if (j.contains("strategy")) {
    s.strategy_set = true;
    try {
      s.strategy.kind = ParseStrategy(GetString(j["strategy"], "strategy"));
    } catch (const ConfigError&) {
      throw;
    } catch (const std::invalid_argument& e) {
      Fail(std::string("config key \"strategy\": ") + e.what());
    }
  }
  if (j.contains("recover")) {
    if (j["recover"].is_null()) s.strategy.recover.reset();
    else if (j["recover"].is_boolean()) s.strategy.recover = j["recover"].get<bool>();
    else Fail("config key \"recover\" must be true, false or null, got " + j["recover"].dump());
  }
  auto positive_int = [&](const char* key, int& dst, long long lo) {
    if (!j.contains(key)) return;
    const long long v = GetInteger(j[key], key);
    if (v < lo || v > 10000000) Fail(std::string("config key \"") + key + "\" must be an integer ≥ " + std::to_string(lo) + ", got " + std::to_string(v));
    dst = static_cast<int>(v);
  };
  positive_int("rollout_length", s.strategy.anneal.rollout_length, 2);
  positive_int("batch", s.strategy.reuse.batch, 1);
  positive_int("episode_length", s.strategy.reuse.episode_length, 0);
  if (j.contains("gamma0")) s.strategy.anneal.gamma0 = GetNumber(j["gamma0"], "gamma0");
  if (j.contains("physics")) {
    const json& ph = j["physics"];
    CheckKeys(ph, "physics", {"lambda_v", "mass", "mp", "l", "I", "M", "bf", "g"});
    auto num = [&](const char* k, double& dst) {
      if (ph.contains(k)) {
        dst = GetNumber(ph[k], std::string("physics.") + k);
        if (!(dst >= 0)) Fail(std::string("config key \"physics.") + k + "\" must be non-negative");
      }
    };
    num("lambda_v", s.pointmass.lambda_v);
    num("mass", s.pointmass.mass);
    num("mp", s.cartpole.mp);
    num("l", s.cartpole.l);
    num("I", s.cartpole.I);
    num("M", s.cartpole.M);
    num("bf", s.cartpole.bf);
    num("g", s.cartpole.g);
  }
  return s;
}

Config ConfigFromFile(const std::string& path, Config base) {
  if (path.empty()) Fail("the config file name must not be empty");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) Fail("cannot read config file " + path + " (no such regular file)");
  const json j = ReadJsonFile(path);  // names the file, line and key of a syntax or range error
  return ConfigFromJson(j, base);  // its messages match the Python module's, key named
}

namespace {

// Expands a weight list to `size` entries (empty = `defaults`, one value = every entry).
Eigen::VectorXd Expand(const std::vector<double>& v, const Eigen::VectorXd& defaults, const std::string& key,
                       const std::string& what) {
  const Eigen::Index size = defaults.size();
  if (v.empty()) return defaults;
  if (v.size() == 1) return Eigen::VectorXd::Constant(size, v[0]);
  if (static_cast<Eigen::Index>(v.size()) != size)
    Fail("config key \"" + key + "\" has " + std::to_string(v.size()) + " entries, expected 1 or " +
         std::to_string(size) + " (" + what + ")");
  return Eigen::Map<const Eigen::VectorXd>(v.data(), size);
}

// The checks every plant's settings pass once their defaults are filled in: ranges, T against
// the p unknowns of the regression (`size_note` names the sizes in the message), W0's shape, the
// strategy's keys, the regression's memory and the lesioned units.
void CheckCommon(const Settings& s, const ResolveOptions& options, const std::string& size_note) {
  if (!(s.dt > 0)) Fail("dt must be positive, got " + std::to_string(s.dt));
  if (!(s.gamma > 0 && s.gamma <= 1)) Fail("gamma must lie in (0, 1], got " + std::to_string(s.gamma));
  if (!(s.sigma2 >= 0)) Fail("sigma2 must be non-negative, got " + std::to_string(s.sigma2));
  if (!(s.tol > 0)) Fail("tol must be positive, got " + std::to_string(s.tol));
  if (!(s.divergence_bound > 0)) Fail("divergence_bound must be positive");
  if (!(s.fall_angle_deg > 0)) Fail("fall_angle must be positive (degrees)");
  if (s.T < 1) Fail("T must be a positive episode length, got " + std::to_string(s.T));
  const int p = s.feature_count();
  if (s.T < p && !options.allow_underdetermined)
    Fail("T = " + std::to_string(s.T) + " is below the number of unknowns p = " + std::to_string(p) + size_note +
         ": the regression would be under-determined");
  if (s.W0 == InitialPolicy::kMatrix && (s.W0_matrix.rows() != s.n || s.W0_matrix.cols() != s.state_dim()))
    Fail("W0 has shape " + std::to_string(s.W0_matrix.rows()) + "×" + std::to_string(s.W0_matrix.cols()) +
         ", expected n × n' = " + std::to_string(s.n) + "×" + std::to_string(s.state_dim()));
  if (!(s.strategy.anneal.gamma0 >= 0 && s.strategy.anneal.gamma0 <= s.gamma))
    Fail("gamma0 must lie in (0, gamma] (0 = chosen from data), got " + std::to_string(s.strategy.anneal.gamma0));
  if (s.strategy.kind == Strategy::kReuse && s.strategy.recover_enabled())
    Fail("\"recover\" is offered with strategy \"anneal\" or \"paper\", not \"reuse\"");
  if (s.strategy.kind == Strategy::kReuse) {
    const int E = s.strategy.reuse.episode_length > 0 ? s.strategy.reuse.episode_length : s.T;
    if (E * s.strategy.reuse.batch < p)
      Fail("reuse: batch × episode_length = " + std::to_string(E * s.strategy.reuse.batch) +
           " is below the number of unknowns p = " + std::to_string(p));
    if (s.strategy.reuse.batch > s.strategy.reuse.max_episodes)
      Fail("reuse: batch must not exceed " + std::to_string(s.strategy.reuse.max_episodes) + " episodes");
  }
  {
    // The regression is a rows × p matrix, copied once by the QR solve (docs/method.md §2).
    const int E = s.strategy.kind == Strategy::kReuse && s.strategy.reuse.episode_length > 0
                      ? s.strategy.reuse.episode_length * s.strategy.reuse.batch
                      : s.T;
    const double rows = std::max<double>(s.T, E);
    const double bytes = 2.0 * rows * p * sizeof(double) + 4.0 * double(p) * p * sizeof(double);
    const double limit = MemoryLimitBytes();
    if (bytes > limit)
      Fail("the regression would need about " + std::to_string(static_cast<long long>(std::ceil(bytes / 1e9))) +
           " GB (T = " + std::to_string(s.T) + " rows x p = " + std::to_string(p) + " unknowns), above the limit of " +
           std::to_string(static_cast<long long>(limit / 1e9)) + " GB (set EPINET_MAX_MEMORY_GB to raise it)");
  }
  if (s.lesion) {
    std::set<int> seen;
    for (int u : s.lesion->units) {
      if (u < 0 || u >= s.n)
        Fail("lesion unit " + std::to_string(u) + " is out of range [0, " + std::to_string(s.n) + ")");
      if (!seen.insert(u).second) Fail("lesion unit " + std::to_string(u) + " is listed twice");
    }
  }
}

// The generic MJCF plant (docs/method.md §9): MuJoCo only, discount annealing from W0 = 0 with
// small-signal data by default.
Settings ResolveMjcf(const Config& c, Settings s, const ResolveOptions& options) {
  if (c.model.empty()) Fail("plant \"mjcf\" needs a model (--model FILE or config key \"model\")");
  if (c.backend == BackendKind::kLinear && c.backend_set)
    Fail("plant \"mjcf\" runs on the MuJoCo backend only (its linear model is MuJoCo's linearisation)");
  s.backend = BackendKind::kMujoco;
  s.keyframe = c.keyframe;
  s.joint_count = c.joint_count;
  s.actuator_count = c.actuator_count;
  s.joint_is_hinge = c.joint_is_hinge;
  if (s.joint_count < 1) Fail("plant \"mjcf\": the model has no slide or hinge joint to map");
  if (static_cast<int>(s.joint_is_hinge.size()) != s.joint_count) s.joint_is_hinge.assign(s.joint_count, 1);
  if (!c.strategy_set) s.strategy.kind = Strategy::kAnneal;
  const int m = s.joint_count;
  s.T = c.T.value_or(std::max(400, s.feature_count() + s.feature_count() / 4));
  s.sigma2 = c.sigma2.value_or(kMjcfSigma2);
  s.tol = c.tol.value_or(kMjcfTol);
  s.theta0_max_deg = 0.0;
  s.W0 = c.W0.value_or(InitialPolicy::kZero);
  Eigen::VectorXd pose_w(m), spread(m);
  for (int i = 0; i < m; ++i) {
    pose_w(i) = s.joint_is_hinge[i] ? kMjcfHingeWeight : kMjcfSlideWeight;
    spread(i) = s.joint_is_hinge[i] ? kMjcfHingeSpread : kMjcfSlideSpread;
  }
  s.cost_qpos = Expand(c.cost_qpos, pose_w, "cost.qpos", "one per mapped joint");
  s.cost_qvel = Expand(c.cost_qvel, pose_w, "cost.qvel", "one per mapped joint");
  s.cost_x = Expand(c.cost_x, Eigen::VectorXd::Constant(s.n, kMjcfNetworkWeight), "cost.x", "one per unit");
  s.cost_u = Expand(c.cost_u, Eigen::VectorXd::Constant(s.n, kMjcfNetworkWeight), "cost.u", "one per unit");
  s.initial_spread = Expand(c.initial_spread, spread, "initial_spread", "one per mapped joint");
  if (!(s.cost_u.minCoeff() > 0)) Fail("config key \"cost.u\" must be positive (R must be positive definite)");
  if (!(s.initial_spread.maxCoeff() > 0)) Fail("config key \"initial_spread\" must have a positive entry");

  if (s.W0 == InitialPolicy::kNominal) Fail("W0 \"nominal\" is defined for the cart-pole only");
  CheckCommon(s, options, " (n = " + std::to_string(s.n) + ", m = " + std::to_string(m) + ")");
  return s;
}

}  // namespace

void ApplyModelRules(Config& c, bool model_without_plant) {
  if (model_without_plant && !c.plant_set) c.plant = PlantKind::kMjcf;
  if (c.plant == PlantKind::kMjcf && !c.backend_set) c.backend = BackendKind::kMujoco;
  if (c.plant != PlantKind::kMjcf && c.backend != BackendKind::kMujoco &&
      (!c.model.empty() || !c.joints.empty() || !c.actuators.empty()))
    throw ConfigError("--model, --joints and --actuators need --backend mujoco");
}

Settings Resolve(const Config& c, const ResolveOptions& options) {
  Settings s;
  s.plant = c.plant;
  s.backend = c.backend;
  s.n = c.n;
  s.dt = c.dt;
  s.gamma = c.gamma;
  s.seed = c.seed;
  s.max_iter = c.max_iter;
  s.W0_matrix = c.W0_matrix;
  s.lesion = c.lesion;
  s.solver = c.solver;
  s.divergence_bound = c.divergence_bound;
  s.pointmass = c.pointmass;
  s.target = c.target;
  s.cartpole = c.cartpole;
  s.strategy = c.strategy;
  s.model = c.model;
  s.joints = c.joints;
  s.actuators = c.actuators;
  s.fall_angle_deg = c.fall_angle_deg;
  const bool mjcf = s.plant == PlantKind::kMjcf;
  if (mjcf) return ResolveMjcf(c, s, options);
  if (!c.keyframe.empty() || !c.cost_qpos.empty() || !c.cost_qvel.empty() || !c.cost_x.empty() ||
      !c.cost_u.empty() || !c.initial_spread.empty())
    Fail("config keys \"keyframe\", \"cost\" and \"initial_spread\" are for plant \"mjcf\"");
  const bool cart = s.plant == PlantKind::kCartPole;
  const bool mujoco = s.backend == BackendKind::kMujoco;
  // Defaults that depend on other keys. The MuJoCo cart-pole: see kMujocoTol and
  // kMujocoSmallSignal*.
  const bool small_signal = mujoco && cart && s.strategy.recover_enabled();
  s.T = c.T.value_or(cart ? 400 : 500);
  s.sigma2 = c.sigma2.value_or(small_signal ? kMujocoSmallSignalSigma2 : 0.01);
  s.tol = c.tol.value_or(mujoco && cart ? kMujocoTol : 1e-6);
  s.theta0_max_deg = c.theta0_max_deg.value_or(small_signal ? kMujocoSmallSignalTheta0Deg : 10.0);
  s.W0 = c.W0.value_or(!cart ? InitialPolicy::kZero : (mujoco ? InitialPolicy::kPaper : InitialPolicy::kNominal));

  if (!(s.theta0_max_deg >= 0 && s.theta0_max_deg < 180)) Fail("theta0_max must lie in [0, 180) degrees");
  if (!cart && !(s.pointmass.mass > 0)) Fail("physics.mass must be positive");
  if (cart) {
    const auto& cp = s.cartpole;
    if (!(cp.M > 0 && cp.mp > 0 && cp.l > 0)) Fail("physics.M, physics.mp and physics.l must be positive");
  }
  if (s.W0 == InitialPolicy::kNominal && !cart) Fail("W0 \"nominal\" is defined for the cart-pole only");
  CheckCommon(s, options, " (n = " + std::to_string(s.n) + ")");
  if (s.lesion) {
    // With every unit lesioned no input reaches the plant: the cart-pole's open loop is
    // unstable (docs/method.md §4), so no admissible policy and no W* exist.
    if (cart && static_cast<int>(s.lesion->units.size()) == s.n)
      Fail("lesioning all " + std::to_string(s.n) + " units leaves the cart-pole with no input: it cannot be stabilised");
  }
  return s;
}

json SettingsToJson(const Settings& s) {
  // Every key of ConfigKeys(): the resolved value where the run uses it, null (the default when
  // read back) where it belongs to another plant or backend, so that config.json fed back as
  // --config gives the same settings and the same config.json.
  json j;
  j["plant"] = ToString(s.plant);
  j["backend"] = ToString(s.backend);
  j["n"] = s.n;
  j["dt"] = s.dt;
  j["gamma"] = s.gamma;
  j["T"] = s.T;
  j["sigma2"] = s.sigma2;
  j["seed"] = s.seed;
  j["tol"] = s.tol;
  j["max_iter"] = s.max_iter;
  j["W0"] = (s.W0 == InitialPolicy::kMatrix) ? MatrixToJson(s.W0_matrix) : json(ToString(s.W0));
  if (s.lesion) {
    json l;
    l["units"] = s.lesion->units;
    l["at"] = s.lesion->after_convergence ? json("converged") : json(s.lesion->at_episode);
    j["lesion"] = l;
  } else {
    j["lesion"] = nullptr;
  }
  j["solver"] = ToString(s.solver);
  j["divergence_bound"] = s.divergence_bound;
  auto vec = [](const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  for (const char* k : {"keyframe", "cost", "initial_spread", "target", "physics", "theta0_max", "model", "joints",
                        "actuators", "fall_angle"})
    j[k] = nullptr;
  if (s.plant == PlantKind::kMjcf) {
    j["keyframe"] = s.keyframe;
    j["cost"] = {{"qpos", vec(s.cost_qpos)}, {"qvel", vec(s.cost_qvel)}, {"x", vec(s.cost_x)}, {"u", vec(s.cost_u)}};
    j["initial_spread"] = vec(s.initial_spread);
  } else if (s.plant == PlantKind::kPointMass) {
    j["target"] = {s.target(0), s.target(1)};
    j["physics"] = {{"lambda_v", s.pointmass.lambda_v}, {"mass", s.pointmass.mass}};
  } else {
    j["theta0_max"] = s.theta0_max_deg;
    const auto& c = s.cartpole;
    j["physics"] = {{"mp", c.mp}, {"l", c.l}, {"I", c.I}, {"M", c.M}, {"bf", c.bf}, {"g", c.g}};
  }
  // The strategy's keys, whichever strategy runs (those of another strategy are its defaults).
  j["strategy"] = ToString(s.strategy.kind);
  j["recover"] = s.strategy.recover ? json(*s.strategy.recover) : json(nullptr);
  j["rollout_length"] = s.strategy.anneal.rollout_length;
  j["gamma0"] = s.strategy.anneal.gamma0;
  j["batch"] = s.strategy.reuse.batch;
  j["episode_length"] = s.strategy.reuse.episode_length;
  if (s.backend == BackendKind::kMujoco) {
    j["model"] = s.model.empty() ? json(nullptr) : json(s.model);  // null: the shipped models/PLANT.xml
    j["joints"] = s.joints;
    j["actuators"] = s.actuators;
    if (s.plant != PlantKind::kPointMass) j["fall_angle"] = s.fall_angle_deg;
  }
  return j;
}

}  // namespace epinet
