#include "epinet/core/output_set.h"

#include <fcntl.h>
#include <stdio.h>
#include <linux/fs.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "epinet/core/error.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

// Room left in a file name for ".NAME.staging.PID" / ".NAME.lock".
constexpr size_t kNameReserve = 24;

void RemoveTree(const std::string& path) {
  std::error_code ec;
  fs::remove_all(path, ec);
}

// "" when an existing `path` can be replaced by a rename over it, else why not. Immutable and
// append-only inodes (chattr +i / +a) refuse the rename (EPERM) whatever the permissions say;
// the flags are read, since trying the rename itself would replace the user's file.
std::string ReplaceBlocker(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return "";  // not openable (e.g. no read permission): the rename is tried at the end
  int flags = 0;
  const bool got = ::ioctl(fd, FS_IOC_GETFLAGS, &flags) == 0;
  ::close(fd);
  if (got && (flags & FS_IMMUTABLE_FL)) return "it is immutable (chattr +i)";
  if (got && (flags & FS_APPEND_FL)) return "it is append-only (chattr +a)";
  return "";
}

// Proves by trying that the existing directory `dir` accepts and gives up a file, as replacing
// it (and removing the old set afterwards) will need: "" or the reason.
std::string DirectoryBlocker(const std::string& dir) {
  if (std::string why = ReplaceBlocker(dir); !why.empty()) return why;
  const std::string probe = dir + "/.epinet-probe." + std::to_string(::getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
  if (fd < 0) return std::string("it does not accept new files (") + std::strerror(errno) + ")";
  ::close(fd);
  if (::unlink(probe.c_str()) != 0) return std::string("its files cannot be removed (") + std::strerror(errno) + ")";
  return "";
}

}  // namespace

namespace detail {

OutputLock::OutputLock(const std::string& path, const std::string& what, bool want_directory) {
  const std::string kind = want_directory ? "directory" : "file";
  if (path.empty()) throw ConfigError(what + " must not be empty");
  std::error_code ec;
  fs::path p = fs::path(path).lexically_normal();
  if (p.has_filename() == false && p.has_parent_path()) p = p.parent_path();  // "dir/" → "dir"
  const std::string base = p.filename().string();
  if (base.empty() || base == "." || base == ".." || p == p.root_path())
    throw ConfigError(what + " " + path + " names no " + kind + " that could be replaced");
  const fs::path abs = fs::absolute(p, ec);
  if (ec) throw ConfigError(what + " " + path + ": " + ec.message());
  target_ = abs.string();
  parent_ = abs.parent_path().string();
  name_ = base;
  if (name_.size() + kNameReserve > NAME_MAX)
    throw ConfigError(what + " " + path + ": the name is too long (" + std::to_string(name_.size()) +
                      " characters, at most " + std::to_string(NAME_MAX - kNameReserve) + ")");
  struct stat st {};
  if (::lstat(target_.c_str(), &st) == 0) {
    if (S_ISLNK(st.st_mode))
      throw ConfigError(what + " " + path + " is a symbolic link; refusing to write through it (name its target)");
    if (want_directory && !S_ISDIR(st.st_mode))
      throw ConfigError(what + " " + path + " exists and is not a directory");
    if (!want_directory && S_ISDIR(st.st_mode)) throw ConfigError(what + " " + path + " is a directory, expected a file");
    if (!want_directory && !S_ISREG(st.st_mode))
      throw ConfigError(what + " " + path + " exists and is not a regular file; refusing to replace it");
  } else if (errno != ENOENT) {
    throw ConfigError("cannot create output " + kind + " " + path + " (" + what + "): " + std::strerror(errno));
  }
  // Create the missing parents, remembering them to undo on failure.
  {
    fs::path q = abs.parent_path();
    std::vector<fs::path> missing;
    while (!q.empty() && ::lstat(q.c_str(), &st) != 0) {
      if (errno != ENOENT) throw ConfigError("cannot create output " + kind + " " + path + " (" + what + "): " + q.string() + ": " + std::strerror(errno));
      missing.push_back(q);
      if (q == q.parent_path()) break;
      q = q.parent_path();
    }
    if (::stat(q.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
      throw ConfigError("cannot create output " + kind + " " + path + " (" + what + "): " + q.string() + " is not a directory");
    for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
      if (::mkdir(it->c_str(), 0777) != 0) {
        const int err = errno;
        // Another run (e.g. the next shard of a job array) created it in the meantime: use it,
        // but it is not ours to remove.
        if (err == EEXIST && ::lstat(it->c_str(), &st) == 0 && S_ISDIR(st.st_mode)) continue;
        Release(false);
        throw ConfigError("cannot create output " + kind + " " + path + " (" + what + "): " + it->string() + ": " +
                          std::strerror(err));
      }
      created_.push_back(it->string());
    }
  }
  lock_path_ = parent_ + "/." + name_ + ".lock";
  for (int attempt = 0; attempt < 100; ++attempt) {
    fd_ = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd_ < 0) {
      const int err = errno;
      Release(false);
      throw ConfigError("cannot create output " + kind + " " + path + " (" + what + "): " + parent_ +
                        " does not accept new files (" + std::strerror(err) + ")");
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      fd_ = -1;
      Release(false);
      throw ConfigError(what + " " + path + " is being written by another epinet run (lock " + lock_path_ + " is held)");
    }
    // The lock file may have been removed by its previous holder between open and flock.
    struct stat by_fd {}, by_name {};
    if (::fstat(fd_, &by_fd) == 0 && ::lstat(lock_path_.c_str(), &by_name) == 0 && by_fd.st_ino == by_name.st_ino &&
        by_fd.st_dev == by_name.st_dev)
      return;
    ::close(fd_);
    fd_ = -1;
  }
  Release(false);
  throw ConfigError("cannot lock " + what + " " + path + " (" + lock_path_ + " keeps changing)");
}

void OutputLock::Release(bool keep_created_parents) {
  if (fd_ >= 0) {
    ::unlink(lock_path_.c_str());  // while still holding the lock (see the inode check above)
    ::close(fd_);
    fd_ = -1;
  }
  if (!keep_created_parents)
    for (auto it = created_.rbegin(); it != created_.rend(); ++it) ::rmdir(it->c_str());
  created_.clear();
}

OutputLock::~OutputLock() { Release(false); }

}  // namespace detail

OutputSet::OutputSet(const std::string& dir, const std::string& what, const OutputSetOptions& options)
    : lock_(dir, what, /*want_directory=*/true), resumable_(options.resumable) {
  // We hold the lock: staging or aside directories of this name are left over from killed runs.
  const std::string prefix_staging = "." + lock_.name() + ".staging.", prefix_old = "." + lock_.name() + ".old.";
  const std::string partial = lock_.parent() + "/." + lock_.name() + ".partial";
  struct stat st {};
  const bool partial_exists = options.resumable && ::lstat(partial.c_str(), &st) == 0;
  if (partial_exists && !S_ISDIR(st.st_mode))
    throw ConfigError(what + " " + dir + ": " + partial + " exists and is not a directory; remove it");
  if (!options.marker.empty()) {
    std::error_code ec;
    const bool exists = fs::is_directory(lock_.target(), ec);
    const bool empty = !exists || fs::is_empty(lock_.target(), ec);
    target_holds_set_ = exists && fs::is_regular_file(lock_.target() + "/" + options.marker, ec);
    if (exists && !empty && !target_holds_set_)
      throw ConfigError(what + " " + dir + " exists and holds no epinet output set (no " + options.marker +
                        "); refusing to replace it (remove it or name another directory)");
    if (target_holds_set_ && !options.resume && !options.force && !options.replace)
      throw ConfigError(what + " " + dir + " already holds an output set; pass --resume to continue it or --force to replace it");
    if (partial_exists && options.resumable && !options.resume && !options.force)
      throw ConfigError(what + " " + dir + " has an unfinished run (" + partial +
                        "); pass --resume to continue it or --force to discard it");
  }
  {
    std::error_code ec;
    if (fs::is_directory(lock_.target(), ec))
      if (const std::string why = DirectoryBlocker(lock_.target()); !why.empty())
        throw ConfigError(what + " " + dir + " cannot be replaced: " + why);
  }
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(lock_.parent(), ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(prefix_staging, 0) == 0 || n.rfind(prefix_old, 0) == 0) RemoveTree(e.path().string());
  }
  if (options.resumable && options.resume && partial_exists) {
    // Only the named files and directories (the journal, a sweep's kept runs) are carried over:
    // anything else in it (a table of an earlier plan, a figure, or the old set itself if a kill
    // fell inside Commit) is removed, so the committed set holds exactly what this run writes.
    staging_ = partial;
    adopted_partial_ = true;
    std::vector<std::string> drop;
    for (const auto& e : fs::directory_iterator(staging_, ec)) {
      const std::string n = e.path().filename().string();
      if (std::find(options.resume_keeps.begin(), options.resume_keeps.end(), n) == options.resume_keeps.end() ||
          e.is_symlink(ec) || !(e.is_regular_file(ec) || e.is_directory(ec)))
        drop.push_back(e.path().string());
    }
    for (const std::string& d : drop) RemoveTree(d);
    return;
  }
  if (partial_exists) RemoveTree(partial);
  staging_ = options.resumable ? partial : lock_.parent() + "/" + prefix_staging + std::to_string(::getpid());
  if (::mkdir(staging_.c_str(), 0777) != 0) {
    const int err = errno;
    throw ConfigError("cannot create output directory " + dir + " (" + what + "): " + std::strerror(err));
  }
}

OutputSet::~OutputSet() {
  if (!committed_ && !(resumable_ && keep_partial_)) RemoveTree(staging_);
}

void OutputSet::Commit() {
  const std::string& target = lock_.target();
  struct stat st {};
  if (::lstat(target.c_str(), &st) != 0) {
    if (::rename(staging_.c_str(), target.c_str()) != 0)
      throw std::runtime_error("cannot move the finished output into place at " + target + ": " + std::strerror(errno));
  } else {
    if (!S_ISDIR(st.st_mode)) throw std::runtime_error(target + " was replaced by a non-directory during the run");
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
      RemoveTree(staging_);  // now the old set
    } else if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) {
      const std::string aside = lock_.parent() + "/." + lock_.name() + ".old." + std::to_string(::getpid());
      if (::rename(target.c_str(), aside.c_str()) != 0 || ::rename(staging_.c_str(), target.c_str()) != 0)
        throw std::runtime_error("cannot move the finished output into place at " + target + ": " + std::strerror(errno));
      RemoveTree(aside);
    } else {
      throw std::runtime_error("cannot move the finished output into place at " + target + ": " + std::strerror(errno));
    }
  }
  committed_ = true;
  lock_.Release(true);
}

OutputFile::OutputFile(const std::string& path, const std::string& what) : lock_(path, what, /*want_directory=*/false) {
  struct stat st {};
  if (::lstat(lock_.target().c_str(), &st) == 0)
    if (const std::string why = ReplaceBlocker(lock_.target()); !why.empty())
      throw ConfigError(what + " " + path + " cannot be replaced: " + why);
}

}  // namespace epinet
