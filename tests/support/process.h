// Running a program from a test: the project's own RunProcessSeparate (core/subprocess.h: an
// argument vector, no shell) with the words of a test's command-line text.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "epinet/core/subprocess.h"

namespace testing_support {

struct Completed {
  int status = -1;  // exit status, 128 + signal, or -1 if the program could not be started
  std::string out, err;
};

// The words of a test's command-line text: split at spaces, with '…' and "…" quoting a word
// that holds spaces (no other shell syntax: no variables, globs or redirections).
inline std::vector<std::string> Words(const std::string& text) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  char quote = 0;
  for (const char c : text) {
    if (quote) {
      if (c == quote) quote = 0;
      else word += c;
    } else if (c == '\'' || c == '"') {
      quote = c;
      in_word = true;
    } else if (c == ' ' || c == '\t' || c == '\n') {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else {
      word += c;
      in_word = true;
    }
  }
  if (quote) throw std::invalid_argument("unbalanced quote in: " + text);
  if (in_word) words.push_back(word);
  return words;
}

// Runs argv in `cwd` (empty: ours) with the entries "NAME=value" of `env` added, and waits.
inline Completed Run(const std::vector<std::string>& argv, const std::string& cwd = "",
                     const std::vector<std::string>& env = {}) {
  const epinet::ProcessResult p = epinet::RunProcessSeparate(argv, {cwd, env});
  return {p.started ? p.exit_code : -1, p.output, p.error_output};
}

// Run(argv) with argv = [program] + Words(args).
inline Completed RunWords(const std::string& program, const std::string& args, const std::string& cwd = "",
                          const std::vector<std::string>& env = {}) {
  std::vector<std::string> argv{program};
  for (std::string& w : Words(args)) argv.push_back(std::move(w));
  return Run(argv, cwd, env);
}

}  // namespace testing_support
