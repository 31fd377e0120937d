// Running a helper program (the plotting scripts) with an argument vector: no shell ever sees
// the arguments, so paths with quotes, spaces or `;` are passed through as they are.
#pragma once

#include <string>
#include <vector>

namespace epinet {

struct ProcessResult {
  bool started = false;  // false: the program could not be run (error says why)
  int exit_code = -1;    // the exit status, or 128 + signal
  std::string output;    // stdout and stderr together (when captured); RunProcessSeparate: stdout
  std::string error_output;  // RunProcessSeparate: stderr
  std::string error;
  long max_rss_kb = -1;  // the child's peak resident set size (wait4's ru_maxrss), once it ran
};

// Runs argv[0] (looked up on PATH unless it contains '/') with argv and waits for it.
// capture = true collects stdout + stderr into `output`; false lets them through to ours.
ProcessResult RunProcess(const std::vector<std::string>& argv, bool capture);

// RunProcess with stdout and stderr captured apart (`output` and `error_output`), in the working
// directory `cwd` (empty: ours) and with the entries "NAME=value" of `env` added to (or
// replacing those of) our environment. For tests and tools that check the two streams.
struct ProcessOptions {
  std::string cwd;
  std::vector<std::string> env;
};
ProcessResult RunProcessSeparate(const std::vector<std::string>& argv, const ProcessOptions& options = {});

// The last non-empty line of a program's output (for a one-line error message).
std::string LastLine(const std::string& output);

// Runs the shipped script scripts/NAME (core/paths.h: ScriptFile, PythonInterpreter) on `dir`.
// Returns "" on success (its output, e.g. a warning that matplotlib is missing, is passed on to
// stderr), else one line saying why it could not run or failed.
std::string RunScript(const std::string& name, const std::string& dir);

}  // namespace epinet
