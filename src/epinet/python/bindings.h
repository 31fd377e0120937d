// The parts of the Python module `epinet` (module.cc puts them together):
//
//   learn.cc   learn, LearnResult (pickle, save, load of an `epinet learn` output)
//   env.cc     Plant, Env / make_env (the Gymnasium API), Box
//   render.cc  render_frames, linearize
#pragma once

#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "epinet/jobs/learn_job.h"

namespace epinet::python {

namespace py = pybind11;

using OutputFiles = std::vector<std::pair<std::string, std::string>>;  // name → contents

// A LearnReport in memory; `files` holds the output files it was loaded from (load, unpickle),
// written back unchanged by save(), so a loaded result saves the set it came from.
struct PyLearnResult {
  std::shared_ptr<const LearnReport> rep;
  std::shared_ptr<const OutputFiles> files;

  const LearnReport& r() const { return *rep; }
  OutputFiles Files() const { return files ? *files : LearnOutputFiles(*rep); }
  // The files of `epinet learn --out` into `dir` (which exists).
  void WriteTo(const std::string& dir) const;
};

void RegisterLearn(py::module_& m);
void RegisterEnv(py::module_& m);
void RegisterRender(py::module_& m);

}  // namespace epinet::python
