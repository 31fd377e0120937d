// Output sets written whole. A command that writes several files into a directory (learn,
// gap, reproduce, merge, render --frames) builds them in a staging directory beside it,
// `.NAME.staging.PID`, and Commit() moves the finished set into place in one step: a fresh
// name is a rename(2); over an existing directory it is renameat2(RENAME_EXCHANGE), an atomic
// swap, after which the old set (now under the staging name) is removed. A reader of DIR
// therefore sees the old set or the new one, never a mix, whenever the process is killed.
// (Where the file system cannot exchange, the old set is renamed aside first; for the instant
// between the two renames DIR is absent, and the next run restores nothing: it only removes
// stale staging directories.)
//
// Both classes hold an exclusive flock(2) on `.NAME.lock` beside the target for their whole
// life, so a second run into the same output refuses at once (exit 2) instead of mixing its
// files with the first one's; the lock file is removed when the lock is released. They refuse
// targets that are symbolic links (they would write through them) or not of the expected
// kind (a device node, a file where a directory is wanted), and prove the parent writable by
// creating the lock file, before any compute. Parents that had to be created are removed
// again if the run ends without committing.
//
// A resumable set (OutputSetOptions::resumable: `reproduce`, `sweep`) stages in `.NAME.partial`
// instead, a name without the process id that outlives a kill (and, with KeepPartial(), a
// failed run), so that a later run with `resume` adopts the finished part (its journal,
// docs/journal.md) instead of removing it. Such a command also
// names a marker file of its sets (`manifest.json`): an existing non-empty DIR without it is
// refused (it is not a set of this command and would be deleted by the swap), and a DIR that
// holds a set, or a `.NAME.partial` beside it, is refused unless the run resumes or forces.
// Commands whose reruns replace their previous set (learn, gap, demo, merge, render --frames,
// the Slurm scripts) name their marker with `replace`: their own earlier set is replaced, but
// any other non-empty directory is refused, since the swap would delete its files.
#pragma once

#include <string>
#include <vector>

namespace epinet {

namespace detail {
// The lock and parent bookkeeping shared by OutputSet and OutputFile.
class OutputLock {
 public:
  OutputLock(const std::string& path, const std::string& what, bool want_directory);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  void Release(bool keep_created_parents);
  const std::string& target() const { return target_; }  // absolute, normalised
  const std::string& parent() const { return parent_; }
  const std::string& name() const { return name_; }

 private:
  std::string target_, parent_, name_, lock_path_;
  std::vector<std::string> created_;  // parents created here, outermost first
  int fd_ = -1;
};
}  // namespace detail

struct OutputSetOptions {
  bool resumable = false;  // stage in .NAME.partial, kept when the process dies
  bool resume = false;     // adopt an existing .NAME.partial; an existing set may be continued
  bool force = false;      // an existing set is replaced, an existing .NAME.partial discarded
  std::string marker;      // the file every set of this command holds; empty: no reuse checks
  bool replace = false;    // a set of this command (its marker) is replaced without --resume/--force
  std::vector<std::string> resume_keeps;  // files and directories of an adopted .NAME.partial kept (the rest is removed)
};

// The options of a command whose reruns replace its own set, marked by `marker`.
inline OutputSetOptions ReplacingSet(const std::string& marker) {
  OutputSetOptions o;
  o.marker = marker;
  o.replace = true;
  return o;
}

class OutputSet {
 public:
  // Checks `dir`, takes its lock and creates (or, resuming, adopts) the staging directory.
  // @throws ConfigError naming `what` (e.g. "--out") and the problem.
  OutputSet(const std::string& dir, const std::string& what, const OutputSetOptions& options = {});
  ~OutputSet();  // without Commit(): the staging directory is removed, DIR is untouched
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  // Where to write the files of the set (a directory that exists).
  const std::string& staging() const { return staging_; }
  // The target (absolute) and whether it held a set (its marker) when the lock was taken.
  const std::string& target() const { return lock_.target(); }
  bool target_holds_set() const { return target_holds_set_; }
  // Whether an existing .NAME.partial was adopted (resume).
  bool adopted_partial() const { return adopted_partial_; }
  // Moves the set into place and releases the lock.  @throws std::runtime_error.
  void Commit();
  // A resumable set's .NAME.partial outlives this object when it is not committed (a run
  // failed: what it finished is resumed by the next run); DIR is untouched.
  void KeepPartial() { keep_partial_ = true; }

 private:
  detail::OutputLock lock_;
  std::string staging_;
  bool committed_ = false, target_holds_set_ = false, adopted_partial_ = false, resumable_ = false,
       keep_partial_ = false;
};

// A single output file (an MP4, a JSON): checked and locked as above; the file itself is
// written by the caller with a temporary file + rename (WriteFileAtomic).
class OutputFile {
 public:
  // @throws ConfigError naming `what` and the problem.
  OutputFile(const std::string& path, const std::string& what);
  void Commit() { lock_.Release(true); }

 private:
  detail::OutputLock lock_;
};

}  // namespace epinet
