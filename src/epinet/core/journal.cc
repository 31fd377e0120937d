#include "epinet/core/journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "epinet/core/io.h"

namespace epinet {

std::string Journal::RecordLine(const std::string& key, const std::string& fingerprint, const nlohmann::json& value) {
  const nlohmann::json record = {{"key", key}, {"fingerprint", fingerprint}, {"value", value}};
  const std::string text = record.dump();
  return ContentHash(text) + " " + text + "\n";
}

Journal::Journal(std::string path, std::string fingerprint) : path_(std::move(path)), fingerprint_(std::move(fingerprint)) {
  Read(path_);
  Open();
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

void Journal::Open() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot open the journal " + path_ + ": " + std::strerror(errno));
  // A kill inside a write leaves a last line without its newline: end it, so that the next
  // record starts a line of its own (the cut one fails its hash and is dropped).
  struct stat st {};
  char last = '\n';
  if (::fstat(fd_, &st) == 0 && st.st_size > 0) {
    const int rd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
    if (rd >= 0) {
      if (::pread(rd, &last, 1, st.st_size - 1) != 1) last = '\n';
      ::close(rd);
    }
  }
  if (last != '\n' && ::write(fd_, "\n", 1) != 1)
    throw std::runtime_error("cannot write the journal " + path_ + ": " + std::strerror(errno));
}

void Journal::Import(const std::string& path) { Read(path); }

void Journal::Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;
  std::string line;
  while (std::getline(in, line)) {
    // A line cut off by a kill has no newline; getline still returns it, and its hash fails.
    const size_t space = line.find(' ');
    if (space != 16 || ContentHash(std::string_view(line).substr(17)) != line.substr(0, 16)) {
      ++counts_.corrupt;
      continue;
    }
    nlohmann::json r = nlohmann::json::parse(line.begin() + 17, line.end(), nullptr, /*allow_exceptions=*/false);
    if (!r.is_object() || !r.contains("key") || !r["key"].is_string() || !r.contains("fingerprint") ||
        !r.contains("value")) {
      ++counts_.corrupt;
      continue;
    }
    if (r["fingerprint"] != fingerprint_) {
      ++counts_.mismatch;
      continue;
    }
    records_[r["key"].get<std::string>()] = std::move(r["value"]);
    ++counts_.loaded;
  }
}

const nlohmann::json* Journal::Find(const std::string& key) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = records_.find(key);
  return it == records_.end() ? nullptr : &it->second;
}

void Journal::Append(const std::string& key, const nlohmann::json& value) {
  const std::string line = RecordLine(key, fingerprint_, value);
  std::lock_guard<std::mutex> lock(mutex_);
  // One write(2) per record: O_APPEND places it whole at the end (a short write is retried, and
  // can only be cut off by the process dying, which leaves a last line that fails its hash).
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t w = ::write(fd_, line.data() + done, line.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error("cannot write the journal " + path_ + ": " + std::strerror(errno));
    }
    done += static_cast<size_t>(w);
  }
  records_[key] = value;
}

void Journal::Compact(const std::vector<std::string>& keys) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string text;
  for (const std::string& k : keys) {
    const auto it = records_.find(k);
    if (it != records_.end()) text += RecordLine(k, fingerprint_, it->second);
  }
  WriteFileAtomic(path_, text);
  Open();
}

}  // namespace epinet
