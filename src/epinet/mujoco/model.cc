#include "epinet/mujoco/model.h"

#include <atomic>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>

#include "epinet/core/error.h"
#include "epinet/core/paths.h"

#include <mujoco/mjxmacro.h>


namespace epinet {
namespace {
// While a model is loaded its warnings are held back here (a model refused by the checks after
// loading then gives one error line, not a warning line too) and replayed once it is accepted.
thread_local std::vector<std::string>* g_held_warnings = nullptr;
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
// The object an mjModel array's row belongs to, for the message: `array` begins with its kind.
std::string RowName(const mjModel* m, const std::string& array, int row) {
  static const std::pair<const char*, int> kinds[] = {
      {"body_", mjOBJ_BODY},   {"jnt_", mjOBJ_JOINT},       {"geom_", mjOBJ_GEOM},       {"site_", mjOBJ_SITE},
      {"cam_", mjOBJ_CAMERA},  {"light_", mjOBJ_LIGHT},     {"tendon_", mjOBJ_TENDON},   {"actuator_", mjOBJ_ACTUATOR},
      {"sensor_", mjOBJ_SENSOR}, {"key_", mjOBJ_KEY},       {"eq_", mjOBJ_EQUALITY},     {"mesh_", mjOBJ_MESH}};
  for (const auto& [prefix, type] : kinds)
    if (array.rfind(prefix, 0) == 0) {
      const char* name = mj_id2name(m, type, row);
      return std::string(prefix, std::strlen(prefix) - 1) + " " + (name && *name ? "\"" + std::string(name) + "\"" : "#" + std::to_string(row));
    }
  if (array.rfind("dof_", 0) == 0 && row < m->nv) return RowName(m, "jnt_", m->dof_jntid[row]);
  return "row " + std::to_string(row);
}

// Every real-valued array of the model (MuJoCo's own list, mjxmacro.h): NaN or ±inf in an
// attribute (ctrlrange="nan 1", frictionloss="nan", gear="inf") is refused here, not found as a
// diverging simulation or an unstabilisable linearisation later.
void CheckFiniteArrays(const mjModel* m, const std::string& path) {
  MJMODEL_POINTERS_PREAMBLE(m)
  (void)nuser_body, (void)nuser_jnt, (void)nuser_geom, (void)nuser_site, (void)nuser_cam, (void)nuser_tendon;
  (void)nuser_actuator, (void)nuser_sensor, (void)nq, (void)nv, (void)na, (void)nu, (void)nmocap;
#define X(type, name, rows, cols)                                                                         \
  if (std::is_same<type, mjtNum>::value) {                                                                \
    const long long count = static_cast<long long>(m->rows) * (cols);                                     \
    for (long long i = 0; i < count; ++i)                                                                 \
      if (!std::isfinite(static_cast<double>(m->name[i])))                                                \
        throw ConfigError("model " + path + ": " + #name + " of " + RowName(m, #name, static_cast<int>(i / (cols))) + \
                          " is not finite (" + Num(static_cast<double>(m->name[i])) + ")");               \
  }
  MJMODEL_POINTERS
#undef X
}

}  // namespace

MjModelPtr LoadMujocoModel(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw ConfigError("model file " + path + " does not exist or is not a regular file");
  char err[1024] = "";
  mjModel* m = nullptr;
  std::vector<std::string> held;
  {
    // The MJCF parser keeps global state; epinet reproduce loads models from several threads.
    static std::mutex load_mutex;
    std::lock_guard<std::mutex> lock(load_mutex);
    g_held_warnings = &held;
    m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
    g_held_warnings = nullptr;
  }
  if (!m) {
    std::string msg = err;
    for (char& c : msg)
      if (c == '\n') c = ' ';
    while (!msg.empty() && msg.back() == ' ') msg.pop_back();
    throw ConfigError("MuJoCo rejected " + path + ": " + (msg.empty() ? "unknown error" : msg));
  }
  MjModelPtr model(m, [](const mjModel* p) { mj_deleteModel(const_cast<mjModel*>(p)); });
  // Options MuJoCo accepts but cannot simulate with: refused here, before any stepping (each
  // step would otherwise warn about an unstable simulation).
  const mjOption& o = m->opt;
  if (!(o.timestep > 0) || !std::isfinite(o.timestep))
    throw ConfigError("model " + path + ": timestep must be a positive number, got " + Num(o.timestep));
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(o.gravity[i]) || !std::isfinite(o.wind[i]) || !std::isfinite(o.magnetic[i]))
      throw ConfigError("model " + path + ": gravity, wind and magnetic must be finite vectors");
  if (!std::isfinite(o.density) || !std::isfinite(o.viscosity))
    throw ConfigError("model " + path + ": density and viscosity must be finite");
  for (int i = 0; i < m->nbody; ++i)
    if (!std::isfinite(m->body_mass[i])) throw ConfigError("model " + path + ": body " + std::to_string(i) + " has a non-finite mass");
  CheckFiniteArrays(m, path);
  for (const std::string& w : held)
    if (mju_user_warning) mju_user_warning(w.c_str());
  return model;
}

MjDataPtr MakeMujocoData(const mjModel* m) {
  mjData* d = mj_makeData(m);
  if (!d) throw std::runtime_error("mj_makeData failed");
  return MjDataPtr(d);
}


namespace {

std::atomic<long> g_warning_count{0};
std::atomic<bool> g_warnings_quiet{false};
std::mutex g_print_mutex;

void PrintLine(const char* prefix, const char* msg) {
  std::lock_guard<std::mutex> lock(g_print_mutex);
  std::string line = msg;
  for (char& c : line)
    if (c == '\n') c = ' ';
  std::fprintf(stderr, "epinet: %s: %s\n", prefix, line.c_str());
}

void RouteMujocoErrors() {
  mju_user_error = [](const char* msg) {
    PrintLine("MuJoCo error", msg);
    std::fflush(stderr);
    std::_Exit(1);  // mju_error must not return; nothing half-written is renamed into place
  };
}

}  // namespace

// Warnings shown on stderr: the first of each kind (its text up to ". Time ="), then at exit a
// line with how often each kind repeated. A diverging simulation warns at every step.
std::mutex g_summary_mutex;
std::map<std::string, long>* g_repeats = nullptr;

void PrintWarningSummary() {
  std::lock_guard<std::mutex> lock(g_summary_mutex);
  if (!g_repeats || g_warnings_quiet) return;
  for (const auto& [kind, n] : *g_repeats)
    if (n > 1) std::fprintf(stderr, "epinet: MuJoCo warning repeated %ld more times: %s\n", n - 1, kind.c_str());
  std::fflush(stderr);
}

void RouteMujocoWarningsToStderr() {
  RouteMujocoErrors();
  {
    std::lock_guard<std::mutex> lock(g_summary_mutex);
    if (!g_repeats) {
      g_repeats = new std::map<std::string, long>;  // lives until exit (read by the atexit handler)
      std::atexit(PrintWarningSummary);
    }
  }
  mju_user_warning = [](const char* msg) {
    if (g_held_warnings) {
      g_held_warnings->push_back(msg);
      return;
    }
    g_warning_count.fetch_add(1, std::memory_order_relaxed);
    if (g_warnings_quiet) return;
    std::string kind = msg;
    const size_t t = kind.find(" Time =");
    if (t != std::string::npos) kind.erase(t);
    bool first = false;
    {
      std::lock_guard<std::mutex> lock(g_summary_mutex);
      first = ++(*g_repeats)[kind] == 1;
    }
    if (first) PrintLine("MuJoCo warning", msg);
  };
}

void CountMujocoWarnings() {
  RouteMujocoErrors();
  mju_user_warning = [](const char* msg) {
    if (g_held_warnings) {
      g_held_warnings->push_back(msg);
      return;
    }
    g_warning_count.fetch_add(1, std::memory_order_relaxed);
  };
}

void SetMujocoWarningsQuiet(bool quiet) { g_warnings_quiet = quiet; }

long MujocoWarningCount() { return g_warning_count.load(); }

std::string MujocoName(const mjModel* m, int type, int id) {
  const char* name = mj_id2name(m, type, id);
  return (name && *name) ? std::string(name) : "#" + std::to_string(id);
}

namespace {

std::string JoinNames(const mjModel* m, int type, int count) {
  std::string s;
  for (int i = 0; i < count; ++i) s += (i ? ", " : "") + MujocoName(m, type, i);
  return s.empty() ? "none" : s;
}

// "#k" (0 ≤ k < total, decimal digits only), as MujocoName prints an object without a name; −1
// otherwise. A real name "#k" wins (mj_name2id is asked first).
int IndexOf(const std::string& name, int total) {
  if (name.size() < 2 || name.size() > 10 || name[0] != '#') return -1;
  long k = 0;
  for (size_t i = 1; i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return -1;
    k = 10 * k + (name[i] - '0');
  }
  return k < total ? static_cast<int>(k) : -1;
}

std::vector<int> ResolveIds(const mjModel* m, int type, const char* what, int total,
                            const std::vector<std::string>& names) {
  std::vector<int> ids;
  if (names.empty()) {
    for (int i = 0; i < total; ++i) ids.push_back(i);
    return ids;
  }
  std::set<int> seen;
  for (const std::string& name : names) {
    int id = mj_name2id(m, type, name.c_str());
    if (id < 0) id = IndexOf(name, total);
    if (id < 0)
      throw ConfigError(std::string("the model has no ") + what + " named \"" + name + "\" (it has: " +
                        JoinNames(m, type, total) + ")");
    if (!seen.insert(id).second) throw ConfigError(std::string(what) + " \"" + name + "\" is listed twice");
    ids.push_back(id);
  }
  return ids;
}

}  // namespace

JointMapping ResolveMapping(const mjModel* m, const std::vector<std::string>& joints,
                            const std::vector<std::string>& actuators, int expected_m, int expected_a) {
  JointMapping map;
  map.joints = ResolveIds(m, mjOBJ_JOINT, "joint", m->njnt, joints);
  map.actuators = ResolveIds(m, mjOBJ_ACTUATOR, "actuator", m->nu, actuators);
  if (expected_m >= 0 && map.m() != expected_m)
    throw ConfigError("the plant needs " + std::to_string(expected_m) + " joints, " +
                      (joints.empty() ? "the model has " : "got ") + std::to_string(map.m()) + " (" +
                      JoinNames(m, mjOBJ_JOINT, m->njnt) + "); choose them with --joints");
  if (expected_a >= 0 && map.a() != expected_a)
    throw ConfigError("the plant needs " + std::to_string(expected_a) + " actuators, " +
                      (actuators.empty() ? "the model has " : "got ") + std::to_string(map.a()) + " (" +
                      JoinNames(m, mjOBJ_ACTUATOR, m->nu) + "); choose them with --actuators");
  if (map.m() == 0) throw ConfigError("the model has no joints");
  if (map.a() == 0) throw ConfigError("the model has no actuators");
  // The plant state is (qpos, qvel) of the mapped joints plus the network (docs/method.md §1):
  // an actuator with its own activation state (dyntype integrator, filter, muscle or user; any
  // actuator, mapped or not, since its activation evolves either way) would be a hidden state.
  for (int a = 0; a < m->nu; ++a) {
    const int dyn = m->actuator_dyntype[a];
    if (dyn == mjDYN_NONE) continue;
    const char* kind = dyn == mjDYN_INTEGRATOR ? "integrator"
                       : dyn == mjDYN_FILTER   ? "filter"
                       : dyn == mjDYN_MUSCLE   ? "muscle"
                                               : "user";
    throw ConfigError("actuator \"" + MujocoName(m, mjOBJ_ACTUATOR, a) + "\" has an activation state (dyntype " +
                      kind + "), which the plant state (qpos, qvel and the network) does not carry; give it " +
                      "dyntype none (e.g. a motor or position actuator without a filter)");
  }
  for (int j : map.joints) {
    const int type = m->jnt_type[j];
    if (type != mjJNT_SLIDE && type != mjJNT_HINGE)
      throw ConfigError("joint \"" + MujocoName(m, mjOBJ_JOINT, j) +
                        "\" is not a slide or hinge joint (free and ball joints cannot carry a plant coordinate; "
                        "choose the slide and hinge joints with --joints)");
    map.joint_names.push_back(MujocoName(m, mjOBJ_JOINT, j));
    map.qpos_adr.push_back(m->jnt_qposadr[j]);
    map.dof_adr.push_back(m->jnt_dofadr[j]);
  }
  for (int a : map.actuators) map.actuator_names.push_back(MujocoName(m, mjOBJ_ACTUATOR, a));
  return map;
}

int SubstepCount(const mjModel* m, double dt) {
  const double h = m->opt.timestep;
  if (!(h > 0)) throw ConfigError("the model's timestep must be positive");
  if (!(dt > 0) || !std::isfinite(dt)) throw ConfigError("the control period dt must be a positive number, got " + Num(dt));
  const double ratio = dt / h;
  if (!(ratio <= kMaxSubsteps + 0.5))
    throw ConfigError("the control period dt = " + Num(dt) + " s is " + Num(ratio) + " model timesteps of " + Num(h) +
                      " s, more than the limit of " + std::to_string(kMaxSubsteps) + " substeps per period");
  const long long N = std::llround(ratio);
  if (N < 1 || std::abs(ratio - static_cast<double>(N)) > 1e-9 * ratio)
    throw ConfigError("the model's timestep " + Num(h) + " s does not divide the control period dt = " + Num(dt) +
                      " s into a whole number of substeps");
  return static_cast<int>(N);
}

void CheckJointTypes(const mjModel* m, const JointMapping& map, const std::vector<int>& types,
                     const std::string& plant) {
  for (size_t i = 0; i < map.joints.size() && i < types.size(); ++i) {
    const int j = map.joints[i];
    if (m->jnt_type[j] != types[i])
      throw ConfigError(std::string("joint \"") + MujocoName(m, mjOBJ_JOINT, j) + "\" must be a " +
                        (types[i] == mjJNT_HINGE ? "hinge" : "slide") + " joint for " + plant);
  }
}

}  // namespace epinet
