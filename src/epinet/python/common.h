// What the Python module's entry points share: keyword checking (one-line errors naming the
// caller's keyword and the accepted ones), paths (os.PathLike, shipped models by name), the run
// arguments of learn / make_plant / make_env resolved as `epinet learn` resolves its flags, the
// problem as a dict, and epinet's warnings as Python warnings.
#pragma once

#include <pybind11/pybind11.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "epinet/plants/problem.h"
#include "epinet/python/convert.h"
#include "epinet/setup/settings.h"

namespace epinet::python {

// The arguments of one call: positional ones in the order of `names`, keyword ones by name or
// alias (an old or CLI-style name for the same argument). Unknown keywords raise a one-line
// TypeError naming the keyword and the accepted names, unless `rest` takes them (learn's config
// keys). Values are converted with errors that name the keyword as the caller wrote it.
class Args {
 public:
  Args(std::string function, const py::args& args, const py::kwargs& kwargs, std::vector<std::string> names,
       std::vector<std::pair<std::string, std::string>> aliases = {}, bool rest = false);

  bool Has(const std::string& name) const;  // given and not None
  bool Given(const std::string& name) const { return values_.contains(py::str(name)); }
  py::object Get(const std::string& name) const;  // None when absent
  // A finite real number (not a bool).  @throws ConfigError naming the keyword.
  std::optional<double> Number(const std::string& name) const;
  double Number(const std::string& name, double fallback) const { return Number(name).value_or(fallback); }
  // An integer (not a bool, no fractional part) in [lo, hi].  @throws ConfigError.
  std::optional<long long> Int(const std::string& name, long long lo, long long hi) const;
  std::optional<bool> Bool(const std::string& name) const;
  std::optional<std::string> Str(const std::string& name) const;
  // A str or os.PathLike, as a path string.  @throws py::type_error naming the keyword.
  std::optional<std::string> Path(const std::string& name) const;
  // The keywords that are not among the names (with `rest`), in call order.
  const py::dict& rest() const { return rest_; }
  // The name the caller used for `name` (an alias or the name itself).
  std::string Spelled(const std::string& name) const;
  const std::string& function() const { return function_; }

 private:
  std::string function_;
  std::vector<std::string> names_;
  py::dict values_;  // canonical name → value
  py::dict spelled_;  // canonical name → the name used
  py::dict rest_;
};

// os.fspath(value) as a C++ string.  @throws py::type_error naming `what` for anything else.
std::string FsPath(py::handle value, const std::string& what);

// A model argument: an existing file as given (relative to the working directory), else a
// shipped model by name ("cartpole" or "cartpole.xml" → <data>/models/cartpole.xml), else as
// given (the loader's error then names it).
std::string ModelPath(const std::string& given);

// The run arguments of learn / make_plant / make_env, applied on top of the config as
// `epinet learn` applies its flags on top of --config (keyword config keys included).
struct RunArgs {
  py::object plant, backend, config, seed, model, joints, actuators;
  py::dict keys;  // further config keys given as keyword arguments (n=10, T=400, …)
};
const std::vector<std::string>& RunArgNames();  // plant, backend, config, seed, model, joints, actuators
RunArgs RunArgsOf(const Args& a);
// Resolve(config + flags) with the rules of `epinet learn`.  @throws ConfigError.
Settings ResolveArgs(const RunArgs& args);
// Resolved settings from a config.json of a run (as `epinet learn --config` reads it).
Settings ResolveSettingsJson(const nlohmann::json& config);

// problem.json's content (matrices as NumPy arrays), plus `backend_info` (problem.json's
// "mujoco", None for the linear backend) and the reference system even when it is the paper's.
py::dict ProblemDict(const Problem& pr);

// Names of the plant coordinates Ψ (MuJoCo: the mapped joints), of Ω = [Ψ; ν; x] and of the
// actuator inputs F.
std::vector<std::string> PositionNames(const Problem& pr);
std::vector<std::string> StateNames(const Problem& pr);
std::vector<std::string> ActuatorNames(const Problem& pr);

// epinet's warnings (MuJoCo's, routed here from any thread; the run's own, such as joints left
// out of the state) are held until the calling thread emits them as Python warnings of class
// epinet.EpinetWarning, one per kind.
void InstallWarningRouting(py::module_& m);
void HoldWarning(const std::string& text);
void EmitWarnings();

}  // namespace epinet::python
