// Output helpers: atomic file writes, matrices as JSON arrays of rows, CSV numbers.
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>

namespace epinet {

// Writes `contents` to `path` atomically: a temporary file in the same directory, flushed,
// then renamed over the target.  @throws std::runtime_error if it cannot be written.
// The old file is never written to (a hard link to it keeps the old contents); a path that
// exists and is not a regular file (a symbolic link, a device) is refused.
void WriteFileAtomic(const std::string& path, const std::string& contents);

// Reads and parses a JSON file.  @throws ConfigError naming the file and line:column of a
// syntax error, or the key of a value it cannot hold (a number beyond a double's range).
// Only regular files of at most kMaxJsonBytes are read (a FIFO or /dev/zero is refused).
constexpr long long kMaxJsonBytes = 64LL << 20;
nlohmann::json ReadJsonFile(const std::string& path);

// Every JSON input (files, --set values, journal records) is parsed with these limits, checked
// while parsing: nesting deeper than kMaxJsonDepth (a grid nested 100 000 deep would overflow
// the stack of every recursive walk after it) and more than kMaxJsonValues values (memory) are
// refused. No input of the program nests deeper than about 8.
constexpr int kMaxJsonDepth = 64;
constexpr long long kMaxJsonValues = 10000000;
// Parses `text`; `name` (a file name, a flag) begins every message.  @throws ConfigError as
// ReadJsonFile does.
nlohmann::json ParseJsonText(const std::string& text, const std::string& name);

// Creates `dir` (and parents).  @throws std::runtime_error naming the directory on failure.
void EnsureDirectory(const std::string& dir);

nlohmann::json MatrixToJson(const Eigen::Ref<const Eigen::MatrixXd>& M);
// @throws std::invalid_argument if `j` is not a rectangular array of arrays of finite numbers.
Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j);
// j[key] of the JSON file `path` as a matrix.  @throws ConfigError naming the file and key when
// it is missing or not a matrix.
Eigen::MatrixXd MatrixField(const nlohmann::json& j, const char* key, const std::string& path);

// A number for CSV: shortest round-trip form, "nan"/"inf" for non-finite values.
std::string CsvNumber(double v);

}  // namespace epinet
