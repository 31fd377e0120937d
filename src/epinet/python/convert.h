// Python ↔ C++ conversions of the module: Python config values → the JSON the command line
// reads (nlohmann::json), JSON → Python objects, and checked NumPy inputs.
#pragma once

#include <pybind11/pybind11.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace epinet::python {

namespace py = pybind11;

// A Python value of a config (dict with str keys, list/tuple, bool, int, float, str, None,
// NumPy scalars and arrays) as JSON. `where` names the value in errors.
// @throws py::type_error for anything JSON cannot hold (e.g. a set or an object).
nlohmann::json ToJson(py::handle value, const std::string& where);

// JSON → Python (dict, list, float, int, bool, str, None). With `matrices`, an array of
// equally long arrays of numbers becomes a 2-D float64 ndarray.
py::object FromJson(const nlohmann::json& j, bool matrices = false);

// A real-valued NumPy input (or anything np.asarray accepts) of shape (n,), as float64.
// @throws py::value_error naming `what`, the expected and the actual shape or dtype.
Eigen::VectorXd ToVector(py::handle value, Eigen::Index n, const char* what);

// A list of non-negative integers (unit indices).  @throws py::value_error.
std::vector<int> ToIndexList(py::handle value, const char* what);

}  // namespace epinet::python
