#include "epinet/python/convert.h"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>

#include <cmath>

#include "epinet/core/error.h"

namespace epinet::python {
namespace {

struct JsonBudget {
  long values = 0;
};

nlohmann::json ToJsonAt(py::handle v, const std::string& where, int depth, JsonBudget& budget);

}  // namespace

nlohmann::json ToJson(py::handle v, const std::string& where) {
  JsonBudget budget;
  return ToJsonAt(v, where, 0, budget);
}

namespace {

nlohmann::json ToJsonAt(py::handle v, const std::string& where, int depth, JsonBudget& budget) {
  using nlohmann::json;
  if (depth > kMaxConfigDepth)
    throw ConfigError(where + ": nested deeper than " + std::to_string(kMaxConfigDepth) +
                      " levels (a dict or list that contains itself?)");
  if (++budget.values > kMaxConfigValues)
    throw ConfigError(where + ": more than " + std::to_string(kMaxConfigValues) + " values");
  if (v.is_none()) return nullptr;
  // bool before int: Python's bool is an int; NumPy's bool_ is neither.
  if (PyBool_Check(v.ptr())) return v.cast<bool>();
  if (py::isinstance(v, py::module_::import("numpy").attr("bool_"))) return v.cast<bool>();
  if (PyLong_Check(v.ptr())) {
    int overflow = 0;
    const long long x = PyLong_AsLongLongAndOverflow(v.ptr(), &overflow);
    if (overflow) throw py::value_error(where + ": integer " + py::str(v).cast<std::string>() + " is out of range");
    return x;
  }
  if (PyFloat_Check(v.ptr())) {
    const double x = v.cast<double>();
    if (!std::isfinite(x))
      throw ConfigError(where + " must be a finite number, got " + py::repr(v).cast<std::string>());
    return x;
  }
  if (PyUnicode_Check(v.ptr())) return v.cast<std::string>();
  if (py::isinstance<py::dict>(v)) {
    json obj = json::object();
    for (auto item : py::reinterpret_borrow<py::dict>(v)) {
      if (!PyUnicode_Check(item.first.ptr()))
        throw py::type_error(where + ": keys must be strings, got " + py::repr(item.first).cast<std::string>());
      const std::string key = item.first.cast<std::string>();
      obj[key] = ToJsonAt(item.second, where + "." + key, depth + 1, budget);
    }
    return obj;
  }
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    json arr = json::array();
    for (auto item : v) arr.push_back(ToJsonAt(item, where, depth + 1, budget));
    return arr;
  }
  // NumPy arrays and scalars (np.int64, np.float32, …): through their Python equivalents.
  if (py::hasattr(v, "tolist") && py::hasattr(v, "dtype")) {
    --budget.values;
    return ToJsonAt(v.attr("tolist")(), where, depth, budget);
  }
  if (PyIndex_Check(v.ptr())) {
    --budget.values;
    return ToJsonAt(py::reinterpret_steal<py::object>(PyNumber_Index(v.ptr())), where, depth, budget);
  }
  if (py::isinstance(v, py::module_::import("os").attr("PathLike")))
    return py::str(py::module_::import("os").attr("fspath")(v)).cast<std::string>();
  throw py::type_error(where + ": a " + py::str(py::type::of(v).attr("__name__")).cast<std::string>() +
                       " cannot be a config value (use dict, list, str, int, float, bool or None)");
}

bool IsMatrix(const nlohmann::json& j) {
  if (!j.is_array() || j.empty()) return false;
  size_t cols = 0;
  for (const auto& row : j) {
    if (!row.is_array() || row.empty()) return false;
    if (cols == 0) cols = row.size();
    if (row.size() != cols) return false;
    for (const auto& x : row)
      if (!x.is_number() && !x.is_null()) return false;
  }
  return true;
}

}  // namespace

py::object FromJson(const nlohmann::json& j, bool matrices) {
  using nlohmann::json;
  switch (j.type()) {
    case json::value_t::null: return py::none();
    case json::value_t::boolean: return py::bool_(j.get<bool>());
    case json::value_t::number_integer: return py::int_(j.get<long long>());
    case json::value_t::number_unsigned: return py::int_(j.get<unsigned long long>());
    case json::value_t::number_float: return py::float_(j.get<double>());
    case json::value_t::string: return py::str(j.get<std::string>());
    case json::value_t::array: {
      if (matrices && IsMatrix(j)) {
        Eigen::MatrixXd M(j.size(), j[0].size());
        for (size_t r = 0; r < j.size(); ++r)
          for (size_t c = 0; c < j[r].size(); ++c)
            M(r, c) = j[r][c].is_null() ? NAN : j[r][c].get<double>();  // MatrixToJson writes NaN as null
        return py::cast(M);
      }
      py::list out;
      for (const auto& x : j) out.append(FromJson(x, matrices));
      return out;
    }
    case json::value_t::object: {
      py::dict out;
      for (const auto& [k, x] : j.items()) out[py::str(k)] = FromJson(x, matrices);
      return out;
    }
    default: return py::none();
  }
}

Eigen::VectorXd ToVector(py::handle value, Eigen::Index n, const char* what) {
  py::module_ np = py::module_::import("numpy");
  py::array a;
  try {
    a = np.attr("asarray")(value);
  } catch (const py::error_already_set&) {
    throw py::value_error(std::string(what) + " must be an array of numbers");
  }
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::value_error(std::string(what) + " must be a real-valued array (float or int), got dtype " +
                          py::str(a.dtype()).cast<std::string>());
  if (a.ndim() != 1 || a.shape(0) != n) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
    shape += a.ndim() == 1 ? ",)" : ")";
    throw py::value_error(std::string(what) + " must have shape (" + std::to_string(n) + ",), got " + shape);
  }
  // float64 and contiguous: read in place; otherwise one converting copy.
  auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  Eigen::VectorXd out = Eigen::Map<const Eigen::VectorXd>(d.data(), n);
  for (Eigen::Index i = 0; i < n; ++i)
    if (!std::isfinite(out(i)))
      throw py::value_error(std::string(what) + " must be finite, got " + std::to_string(out(i)) + " at index " +
                            std::to_string(i));
  return out;
}

py::array_t<double> ToArray(const Eigen::VectorXd& v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

std::vector<int> ToIndexList(py::handle value, const char* what) {
  std::vector<int> out;
  if (value.is_none()) return out;
  if (PyUnicode_Check(value.ptr()) || !py::isinstance<py::iterable>(value))
    throw py::value_error(std::string(what) + " must be a list of unit indices");
  for (auto item : value) {
    if (PyBool_Check(item.ptr()) || !PyIndex_Check(item.ptr()))
      throw py::value_error(std::string(what) + " must be a list of unit indices, got " +
                            py::repr(item).cast<std::string>());
    const long long u = py::reinterpret_steal<py::int_>(PyNumber_Index(item.ptr())).cast<long long>();
    if (u < 0 || u > 1000000) throw py::value_error(std::string(what) + ": unit index " + std::to_string(u) + " is out of range");
    out.push_back(static_cast<int>(u));
  }
  return out;
}

}  // namespace epinet::python
