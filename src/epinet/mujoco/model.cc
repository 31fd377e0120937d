#include "epinet/mujoco/model.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>
#include <stdexcept>

#include "epinet/core/error.h"
#include "epinet/core/paths.h"


namespace epinet {
namespace {
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
}  // namespace

MjModelPtr LoadMujocoModel(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw ConfigError("model file " + path + " does not exist or is not a regular file");
  char err[1024] = "";
  mjModel* m = nullptr;
  {
    // The MJCF parser keeps global state; epinet reproduce loads models from several threads.
    static std::mutex load_mutex;
    std::lock_guard<std::mutex> lock(load_mutex);
    m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
  }
  if (!m) {
    std::string msg = err;
    for (char& c : msg)
      if (c == '\n') c = ' ';
    while (!msg.empty() && msg.back() == ' ') msg.pop_back();
    throw ConfigError("MuJoCo rejected " + path + ": " + (msg.empty() ? "unknown error" : msg));
  }
  return MjModelPtr(m, [](const mjModel* p) { mj_deleteModel(const_cast<mjModel*>(p)); });
}

MjDataPtr MakeMujocoData(const mjModel* m) {
  mjData* d = mj_makeData(m);
  if (!d) throw std::runtime_error("mj_makeData failed");
  return MjDataPtr(d);
}

std::string DefaultModelPath(PlantKind plant) { return ModelFile(std::string(ToString(plant)) + ".xml"); }

namespace {

std::atomic<long> g_warning_count{0};

void PrintLine(const char* prefix, const char* msg) {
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

void RouteMujocoWarningsToStderr() {
  RouteMujocoErrors();
  mju_user_warning = [](const char* msg) { PrintLine("MuJoCo warning", msg); };
}

void CountMujocoWarnings() {
  RouteMujocoErrors();
  mju_user_warning = [](const char*) { g_warning_count.fetch_add(1, std::memory_order_relaxed); };
}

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

std::vector<int> ResolveIds(const mjModel* m, int type, const char* what, int total,
                            const std::vector<std::string>& names) {
  std::vector<int> ids;
  if (names.empty()) {
    for (int i = 0; i < total; ++i) ids.push_back(i);
    return ids;
  }
  std::set<int> seen;
  for (const std::string& name : names) {
    const int id = mj_name2id(m, type, name.c_str());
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
  const double ratio = dt / h;
  const long long N = std::llround(ratio);
  if (N < 1 || std::abs(ratio - static_cast<double>(N)) > 1e-9 * ratio)
    throw ConfigError("the model's timestep " + Num(h) + " s does not divide the control period dt = " + Num(dt) +
                      " s into a whole number of substeps");
  return static_cast<int>(N);
}

}  // namespace epinet
