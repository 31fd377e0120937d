// Python ↔ C++ conversions of the module: Python config values → the JSON the command line
// reads (nlohmann::json), JSON → Python objects, and checked NumPy inputs.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace epinet::python {

namespace py = pybind11;

// Limits on a config given as Python values, as on a JSON file's: nesting depth (a dict or list
// inside another counts one level) and the number of values in all.
constexpr int kMaxConfigDepth = 64;
constexpr long kMaxConfigValues = 1000000;

// A Python value of a config (dict with str keys, list/tuple, bool, int, float, str, None,
// NumPy scalars and arrays, os.PathLike as its path) as JSON. `where` names the value in errors.
// @throws py::type_error for anything JSON cannot hold (e.g. a set or an object);
// ConfigError for a NaN or infinite number, a nesting deeper than kMaxConfigDepth (a dict that
// contains itself) or more than kMaxConfigValues values.
nlohmann::json ToJson(py::handle value, const std::string& where);

// JSON → Python (dict, list, float, int, bool, str, None). With `matrices`, an array of
// equally long arrays of numbers becomes a 2-D float64 ndarray.
py::object FromJson(const nlohmann::json& j, bool matrices = false);

// A real-valued NumPy input (or anything np.asarray accepts) of shape (n,), as float64, every
// entry finite.  @throws py::value_error naming `what`, the expected and the actual shape or
// dtype, or the first entry that is NaN or infinite.
Eigen::VectorXd ToVector(py::handle value, Eigen::Index n, const char* what);

// A 1-D float64 ndarray (n,) holding a copy of v (typed as 1-D in signatures, unlike Eigen's caster).
py::array_t<double> ToArray(const Eigen::VectorXd& v);

// A list of non-negative integers (unit indices).  @throws py::value_error.
std::vector<int> ToIndexList(py::handle value, const char* what);

}  // namespace epinet::python
