// The Python module `epinet`: a thin layer over the jobs the command line runs.
//
//   learn, LearnResult, load   learn.cc: Config (dict or JSON file, keyword arguments on top, as
//                              the CLI's flags on top of --config) → Resolve → Settings →
//                              MakeBackend → RunLearn (jobs/learn_job.h); save() and pickling are
//                              the files of `epinet learn --out`
//   make_plant, Plant          env.cc: the Plant a learner run drives
//   make_env, Env, Box         env.cc: that plant behind the Gymnasium API
//   linearize, render_frames   render.cc: RunLinearize, RunRenderJob (jobs/)
//
// Every C++ computation runs with the GIL released. ConfigError (core/error.h) becomes
// epinet.ConfigError, a ValueError subclass with the command line's one-line message.
#include <pybind11/pybind11.h>

#include "epinet/core/error.h"
#include "epinet/core/version.h"
#include "epinet/python/bindings.h"
#include "epinet/python/common.h"

PYBIND11_MODULE(epinet, m) {
  using namespace epinet;
  using namespace epinet::python;
  m.doc() =
      "epinet: episodically adapted network-based controllers (model-free LSPI on a quadratic\n"
      "Q-function; a network of n integrating units drives a plant). The functions run the same\n"
      "jobs as the `epinet` command line; configs take the keys of its JSON configs.";
  m.attr("__version__") = version();
  m.attr("git_commit") = git_commit();
  InstallWarningRouting(m);

  auto& config_error = py::register_exception<ConfigError>(m, "ConfigError", PyExc_ValueError);
  config_error.doc() =
      "Bad input (config key, plant, backend, model, output directory): a ValueError whose message\n"
      "is the one line `epinet` prints after 'epinet: error: '.";

  RegisterLearn(m);
  RegisterEnv(m);
  RegisterRender(m);
}
