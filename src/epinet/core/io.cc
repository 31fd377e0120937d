#include "epinet/core/io.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "epinet/core/error.h"

namespace epinet {

void WriteFileAtomic(const std::string& path, const std::string& contents) {
  // A new inode, never the old one: a hard link to the previous file keeps the previous
  // contents, and a symbolic link or a device node at `path` is refused, not written through
  // or replaced.
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw std::runtime_error("refusing to replace " + path + ": it is not a regular file");
  std::string tmp = path + ".tmp.XXXXXX";
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  ::fchmod(fd, 0644);
  size_t done = 0;
  while (done < contents.size()) {
    const ssize_t k = ::write(fd, contents.data() + done, contents.size() - done);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("cannot write " + path + ": " + std::strerror(err));
    }
    done += static_cast<size_t>(k);
  }
  if (::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + path);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot move the finished file into place at " + path);
  }
}

nlohmann::json ReadJsonFile(const std::string& path) {
  // Only a regular file of sane size: a FIFO would block the open, /dev/zero never end.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw ConfigError("cannot read " + path + ": " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw ConfigError("cannot read " + path + ": not a regular file");
  if (st.st_size > kMaxJsonBytes)
    throw ConfigError("cannot read " + path + ": " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                      std::to_string(kMaxJsonBytes));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("cannot read " + path);
  std::stringstream buf;
  buf << in.rdbuf();
  return ParseJsonText(buf.str(), path);
}

nlohmann::json ParseJsonText(const std::string& text, const std::string& name) {
  std::string last_key;
  long long values = 0;
  const nlohmann::json::parser_callback_t track = [&](int depth, nlohmann::json::parse_event_t ev, nlohmann::json& v) {
    if (ev == nlohmann::json::parse_event_t::key && v.is_string()) last_key = v.get<std::string>();
    if (depth >= kMaxJsonDepth)  // depth counts the containers around this one
      throw ConfigError(name + ": JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    if (ev == nlohmann::json::parse_event_t::value && ++values > kMaxJsonValues)
      throw ConfigError(name + ": more than " + std::to_string(kMaxJsonValues) + " JSON values");
    return true;
  };
  auto where = [&](size_t byte) {
    size_t line = 1, col = 1;
    for (size_t i = 0; i < byte && i < text.size(); ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    return name + ":" + std::to_string(line) + ":" + std::to_string(col);
  };
  try {
    return nlohmann::json::parse(text, track);
  } catch (const nlohmann::json::parse_error& e) {
    // "[json.exception.parse_error.101] parse error at line 1, column 14: syntax error while
    // parsing value - invalid literal; last read: '...'" → "syntax error ... invalid literal".
    std::string what = e.what();
    const size_t colon = what.find(": ");
    if (colon != std::string::npos) what = what.substr(colon + 2);
    const size_t last = what.find("; last read");
    if (last != std::string::npos) what.erase(last);
    throw ConfigError("malformed JSON at " + where(e.byte > 0 ? e.byte - 1 : 0) + ": " + what);
  } catch (const nlohmann::json::exception& e) {
    // A number too large for a double (1e400) and similar: name the key it belongs to.
    std::string what = e.what();
    const size_t bracket = what.find("] ");
    throw ConfigError(name + ": " + (last_key.empty() ? std::string("value") : "key \"" + last_key + "\"") + ": " +
                      (bracket == std::string::npos ? what : what.substr(bracket + 2)));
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

Eigen::MatrixXd MatrixField(const nlohmann::json& j, const char* key, const std::string& path) {
  if (!j.contains(key)) throw ConfigError(path + " has no \"" + key + "\"");
  try {
    return MatrixFromJson(j[key]);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(path + " \"" + key + "\": " + e.what());
  }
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
