// Output helpers: atomic file writes, matrices as JSON arrays of rows, CSV numbers.
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>

namespace epinet {

// Writes `contents` to `path` atomically: a temporary file in the same directory, flushed,
// then renamed over the target.  @throws std::runtime_error if it cannot be written.
void WriteFileAtomic(const std::string& path, const std::string& contents);

// Creates `dir` (and parents).  @throws std::runtime_error naming the directory on failure.
void EnsureDirectory(const std::string& dir);

nlohmann::json MatrixToJson(const Eigen::Ref<const Eigen::MatrixXd>& M);
// @throws std::invalid_argument if `j` is not a rectangular array of arrays of finite numbers.
Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j);

// A number for CSV: shortest round-trip form, "nan"/"inf" for non-finite values.
std::string CsvNumber(double v);

}  // namespace epinet
