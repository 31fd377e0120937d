#include "epinet/core/io.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace epinet {

void WriteFileAtomic(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + path);
    out << contents;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw std::runtime_error("cannot write " + path);
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot move the finished file into place at " + path);
  }
}

void EnsureDirectory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw std::runtime_error("cannot create directory " + dir + (ec ? ": " + ec.message() : ""));
}

nlohmann::json MatrixToJson(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j) {
  if (!j.is_array() || j.empty()) throw std::invalid_argument("a matrix must be a non-empty array of rows");
  const size_t rows = j.size();
  if (!j[0].is_array()) throw std::invalid_argument("a matrix must be an array of rows (arrays)");
  const size_t cols = j[0].size();
  Eigen::MatrixXd M(rows, cols);
  for (size_t i = 0; i < rows; ++i) {
    if (!j[i].is_array() || j[i].size() != cols)
      throw std::invalid_argument("matrix row " + std::to_string(i) + " does not have " + std::to_string(cols) + " entries");
    for (size_t c = 0; c < cols; ++c) {
      const auto& v = j[i][c];
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        throw std::invalid_argument("matrix entry (" + std::to_string(i) + ", " + std::to_string(c) + ") is not a finite number");
      M(i, c) = v.get<double>();
    }
  }
  return M;
}

std::string CsvNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  // Prefer the shortest representation that round-trips.
  for (int prec = 6; prec < 17; ++prec) {
    char shorter[32];
    std::snprintf(shorter, sizeof shorter, "%.*g", prec, v);
    if (std::strtod(shorter, nullptr) == v) return shorter;
  }
  return buf;
}

}  // namespace epinet
