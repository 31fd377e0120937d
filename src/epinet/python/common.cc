#include "epinet/python/common.h"

#include <mujoco/mujoco.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>

#include "epinet/core/error.h"
#include "epinet/core/paths.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/mujoco/model.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"

namespace epinet::python {

namespace fs = std::filesystem;

namespace {

std::string Repr(py::handle v) { return py::repr(v).cast<std::string>(); }

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

// ---- arguments ------------------------------------------------------------------------------------

Args::Args(std::string function, const py::args& args, const py::kwargs& kwargs, std::vector<std::string> names,
           std::vector<std::pair<std::string, std::string>> aliases, bool rest)
    : function_(std::move(function)), names_(std::move(names)) {
  if (args.size() > names_.size())
    throw py::type_error(function_ + "() takes at most " + std::to_string(names_.size()) + " positional arguments (" +
                         std::to_string(args.size()) + " given)");
  for (size_t i = 0; i < args.size(); ++i) {
    values_[py::str(names_[i])] = args[i];
    spelled_[py::str(names_[i])] = py::str(names_[i]);
  }
  for (auto item : kwargs) {
    const std::string key = py::str(item.first);
    std::string name;
    for (const std::string& n : names_)
      if (n == key) name = n;
    for (const auto& [alias, target] : aliases)
      if (alias == key) name = target;
    if (name.empty()) {
      if (rest) {
        rest_[item.first] = item.second;
        continue;
      }
      std::vector<std::string> accepted = names_;
      for (const auto& [alias, target] : aliases) accepted.push_back(alias);
      std::string hint;
      const py::list close = py::module_::import("difflib").attr("get_close_matches")(key, accepted, 1);
      if (!close.empty()) hint = " (did you mean '" + close[0].cast<std::string>() + "'?)";
      throw py::type_error(function_ + "() got an unexpected keyword argument '" + key + "'" + hint +
                           "; accepted: " + Join(names_));
    }
    if (values_.contains(py::str(name)))
      throw py::type_error(function_ + "() got multiple values for argument '" + name + "'" +
                           (name != key ? " (as '" + key + "')" : ""));
    values_[py::str(name)] = item.second;
    spelled_[py::str(name)] = py::str(key);
  }
}

bool Args::Has(const std::string& name) const {
  return values_.contains(py::str(name)) && !values_[py::str(name)].is_none();
}

py::object Args::Get(const std::string& name) const {
  return values_.contains(py::str(name)) ? py::reinterpret_borrow<py::object>(values_[py::str(name)]) : py::none();
}

std::string Args::Spelled(const std::string& name) const {
  return spelled_.contains(py::str(name)) ? spelled_[py::str(name)].cast<std::string>() : name;
}

std::optional<double> Args::Number(const std::string& name) const {
  if (!Has(name)) return std::nullopt;
  const py::object v = Get(name);
  const std::string what = function_ + "(): " + Spelled(name);
  if (PyBool_Check(v.ptr()) || PyUnicode_Check(v.ptr()) || !PyNumber_Check(v.ptr()))
    throw py::type_error(what + " must be a number, got " + Repr(v));
  PyObject* f = PyNumber_Float(v.ptr());
  if (!f) throw py::error_already_set();
  const double x = PyFloat_AsDouble(f);
  Py_DECREF(f);
  if (!std::isfinite(x)) throw ConfigError(what + " must be a finite number, got " + Repr(v));
  return x;
}

std::optional<long long> Args::Int(const std::string& name, long long lo, long long hi) const {
  if (!Has(name)) return std::nullopt;
  const py::object v = Get(name);
  const std::string what = function_ + "(): " + Spelled(name);
  if (PyBool_Check(v.ptr()) || !PyIndex_Check(v.ptr())) {
    if (PyFloat_Check(v.ptr()) && !std::isfinite(v.cast<double>()))
      throw ConfigError(what + " must be a finite integer, got " + Repr(v));
    throw py::type_error(what + " must be an integer, got " + Repr(v));
  }
  int overflow = 0;
  const py::object idx = py::reinterpret_steal<py::object>(PyNumber_Index(v.ptr()));
  const long long x = PyLong_AsLongLongAndOverflow(idx.ptr(), &overflow);
  if (overflow || x < lo || x > hi)
    throw ConfigError(what + " must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + Repr(v));
  return x;
}

std::optional<bool> Args::Bool(const std::string& name) const {
  if (!Has(name)) return std::nullopt;
  const py::object v = Get(name);
  if (!PyBool_Check(v.ptr()) && !py::isinstance(v, py::module_::import("numpy").attr("bool_")))
    throw py::type_error(function_ + "(): " + Spelled(name) + " must be True or False, got " + Repr(v));
  return v.cast<bool>();
}

std::optional<std::string> Args::Str(const std::string& name) const {
  if (!Has(name)) return std::nullopt;
  const py::object v = Get(name);
  if (!PyUnicode_Check(v.ptr())) throw py::type_error(function_ + "(): " + Spelled(name) + " must be a str, got " + Repr(v));
  return v.cast<std::string>();
}

std::optional<std::string> Args::Path(const std::string& name) const {
  if (!Has(name)) return std::nullopt;
  return FsPath(Get(name), function_ + "(): " + Spelled(name));
}

std::string FsPath(py::handle value, const std::string& what) {
  if (!PyUnicode_Check(value.ptr()) && !py::isinstance(value, py::module_::import("os").attr("PathLike")))
    throw py::type_error(what + " must be a path (str or os.PathLike), got " + Repr(value));
  py::object p = py::module_::import("os").attr("fspath")(value);
  if (!PyUnicode_Check(p.ptr())) throw py::type_error(what + " must be a text path, got " + Repr(p));
  const std::string s = p.cast<std::string>();
  if (s.empty()) throw ConfigError(what + " must not be empty");
  if (s.find('\0') != std::string::npos) throw ConfigError(what + " must not contain a NUL character");
  return s;
}

std::string ModelPath(const std::string& given) {
  std::error_code ec;
  if (fs::exists(given, ec) || given.find('/') != std::string::npos) return given;
  for (const std::string& name : {given, given + ".xml"}) {
    try {
      const std::string shipped = ModelFile(name);
      if (fs::is_regular_file(shipped, ec)) return shipped;
    } catch (const ConfigError&) {  // no data directory: the name stays as given
    }
  }
  return given;
}

// ---- run arguments --------------------------------------------------------------------------------

const std::vector<std::string>& RunArgNames() {
  static const std::vector<std::string> names = {"plant", "backend", "config", "seed", "model", "joints", "actuators"};
  return names;
}

RunArgs RunArgsOf(const Args& a) {
  RunArgs r{a.Get("plant"), a.Get("backend"), a.Get("config"), a.Get("seed"), py::none(), a.Get("joints"),
            a.Get("actuators"), py::dict()};
  if (a.Has("model")) r.model = py::str(ModelPath(*a.Path("model")));
  for (auto item : a.rest()) r.keys[item.first] = item.second;
  return r;
}

Settings ResolveArgs(const RunArgs& a) {
  Config c;
  if (!a.config.is_none()) {
    if (py::isinstance<py::dict>(a.config)) {
      c = ConfigFromJson(ToJson(a.config, "config"), c);
    } else if (PyUnicode_Check(a.config.ptr()) || py::isinstance(a.config, py::module_::import("os").attr("PathLike"))) {
      c = ConfigFromFile(FsPath(a.config, "config"), c);
    } else {
      throw py::type_error("config must be a dict of config keys or the path of a JSON config file, got " +
                           Repr(a.config));
    }
  }
  nlohmann::json flags = nlohmann::json::object();
  auto put = [&](const char* key, const py::object& v) {
    if (!v.is_none()) flags[key] = ToJson(v, key);
  };
  put("plant", a.plant);
  put("backend", a.backend);
  put("seed", a.seed);
  put("model", a.model);
  put("joints", a.joints);
  put("actuators", a.actuators);
  for (auto item : a.keys) {
    const std::string key = py::str(item.first);
    flags[key] = ToJson(item.second, key);
  }
  if (!flags.empty()) c = ConfigFromJson(flags, c);
  // The rules `epinet learn` applies to its merged config (setup/settings.h); model= without
  // plant= is the generic MJCF plant, as --model without --plant.
  ApplyModelRules(c, a.plant.is_none() && !a.model.is_none());
  return Resolve(c);  // a plant that takes any model resolves its defaults from it
}

Settings ResolveSettingsJson(const nlohmann::json& config) {
  ResolveOptions options;
  options.allow_unused_keys = true;  // config.json records every key, used by the run or not
  return Resolve(ConfigFromJson(config), options);
}

py::dict ProblemDict(const Problem& pr) {
  py::dict d = FromJson(ProblemJson(pr), true);
  if (d.contains("mujoco")) PyDict_DelItemString(d.ptr(), "mujoco");
  const AugmentedSystem ref = pr.ReferenceSystem();
  d["A_reference"] = ref.A;
  d["B_reference"] = ref.B;
  d["Omega0_mean"] = Eigen::VectorXd(pr.D.mean);
  d["Omega0_half_width"] = Eigen::VectorXd(pr.D.half_width);
  d["backend_info"] = FromJson(pr.backend_info);
  return d;
}

std::vector<std::string> PositionNames(const Problem& pr) {
  if (pr.backend_info.is_object() && pr.backend_info.contains("joints"))
    return pr.backend_info["joints"].get<std::vector<std::string>>();
  return pr.plant().CoordinateNames(pr.m).first;
}

std::vector<std::string> StateNames(const Problem& pr) {
  const std::vector<std::string> pos = PositionNames(pr);
  std::vector<std::string> out = pos;
  if (pr.backend_info.is_null()) {  // the linear model: the plant's own names
    for (const std::string& v : pr.plant().CoordinateNames(pr.m).second) out.push_back(v);
  } else {
    for (const std::string& p : pos) out.push_back(p.size() > 1 && p[0] == 'p' && std::isdigit(p[1]) ? "v" + p.substr(1) : p + "_vel");
  }
  for (int i = 0; i < pr.n; ++i) out.push_back("x" + std::to_string(i));
  return out;
}

std::vector<std::string> ActuatorNames(const Problem& pr) {
  if (pr.backend_info.is_object() && pr.backend_info.contains("actuators"))
    return pr.backend_info["actuators"].get<std::vector<std::string>>();
  const int a = static_cast<int>(pr.b.rows());
  if (a == 1) return {"F"};
  std::vector<std::string> out;
  for (int i = 0; i < a; ++i) out.push_back("F" + std::to_string(i + 1));
  return out;
}

// ---- warnings -------------------------------------------------------------------------------------

namespace {

std::mutex g_warnings_mutex;
std::vector<std::string> g_warnings;  // held, in order, one per kind
std::map<std::string, long> g_warning_kinds;
PyObject* g_warning_class = nullptr;

}  // namespace

void HoldWarning(const std::string& text) {
  std::string kind = text;
  const size_t t = kind.find(" Time =");  // MuJoCo's repeated warnings differ only in the time
  if (t != std::string::npos) kind.erase(t);
  std::lock_guard<std::mutex> lock(g_warnings_mutex);
  if (g_warning_kinds[kind]++ == 0) g_warnings.push_back(kind);
}

void EmitWarnings() {
  std::vector<std::string> held;
  std::map<std::string, long> kinds;
  {
    std::lock_guard<std::mutex> lock(g_warnings_mutex);
    held.swap(g_warnings);
    kinds.swap(g_warning_kinds);
  }
  for (const std::string& w : held) {
    std::string text = w;
    for (char& c : text)
      if (c == '\n') c = ' ';
    const long repeats = kinds[w];
    if (repeats > 1) text += " (" + std::to_string(repeats) + " times)";
    if (PyErr_WarnEx(g_warning_class, text.c_str(), 1) != 0) throw py::error_already_set();
  }
}

void InstallWarningRouting(py::module_& m) {
  // MuJoCo's fatal errors as the command line handles them (one line, exit 1); its warnings are
  // held here instead of printed (no MUJOCO_LOG.TXT in the working directory either).
  RouteMujocoWarningsToStderr();
  mju_user_warning = [](const char* msg) { HoldWarning(std::string("MuJoCo warning: ") + msg); };
  // Never destroyed: a Python object must not outlive the interpreter in a static destructor.
  auto* cls = new py::exception<void>(m, "EpinetWarning", PyExc_UserWarning);
  g_warning_class = cls->ptr();
  cls->doc() = "A warning of epinet's (MuJoCo's warnings, joints left out of the state, ...).";
}

}  // namespace epinet::python
