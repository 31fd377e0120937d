// A journal of finished work items, so that an interrupted command can resume (docs/journal.md).
//
// One record a line, `HASH JSON\n`, where JSON is {"key": K, "fingerprint": F, "value": V}
// written compactly (keys sorted) and HASH is ContentHash(JSON). `key` names a work item by its
// settings (two different items must never share a key), `fingerprint` the program and
// everything common to all items (version, git commit), `value` the item's result. A record is
// appended with one write(2) to a file opened O_APPEND, so a process killed at any instant
// leaves whole records and at most one cut-off last line. On reading, a line whose hash does not
// match (cut off, edited, corrupted), that does not parse, or whose fingerprint differs is
// dropped — its item is computed again — and counted; a later record of a key replaces an
// earlier one.
#pragma once

#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "epinet/core/hash.h"

namespace epinet {

class Journal {
 public:
  struct Counts {
    size_t loaded = 0;     // records accepted
    size_t corrupt = 0;    // lines whose hash or JSON failed
    size_t mismatch = 0;   // whole records of another fingerprint (another build or settings)
  };

  // Reads `path` if it exists (see above) and opens it for appending (creating it).
  // @throws std::runtime_error if it cannot be created.
  Journal(std::string path, std::string fingerprint);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  // Also accepts the records of another journal (read only), e.g. the finished set's.
  // A missing file is no error.
  void Import(const std::string& path);

  // The value recorded for `key`, or nullptr.
  const nlohmann::json* Find(const std::string& key) const;

  // Records `key` → `value` (replacing an earlier value). Thread-safe.
  // @throws std::runtime_error when the write fails.
  void Append(const std::string& key, const nlohmann::json& value);

  // Rewrites the file (temporary file + rename) with the records of `keys` alone, in that
  // order: a deterministic journal of exactly the finished set. Keys without a record are
  // skipped.
  void Compact(const std::vector<std::string>& keys);

  const Counts& counts() const { return counts_; }
  const std::string& path() const { return path_; }

  // The line of one record (with its newline), as Append writes it.
  static std::string RecordLine(const std::string& key, const std::string& fingerprint, const nlohmann::json& value);

 private:
  void Read(const std::string& path);
  void Open();

  std::string path_, fingerprint_;
  std::map<std::string, nlohmann::json> records_;
  Counts counts_;
  int fd_ = -1;
  mutable std::mutex mutex_;
};

}  // namespace epinet
