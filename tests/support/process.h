// Running a program from a test without a shell: an argument vector, an optional working
// directory and extra environment entries, stdout and stderr captured apart. (The program under
// test starts its own helpers the same way, core/subprocess.h.)
#pragma once

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

extern char** environ;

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

inline std::string ReadWhole(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs argv (argv[0] looked up on PATH unless it holds a '/') in `cwd` (empty: ours), with the
// entries "NAME=value" of `env` added to (or replacing those in) our environment, and waits.
inline Completed Run(const std::vector<std::string>& argv, const std::string& cwd = "",
                     const std::vector<std::string>& env = {}) {
  Completed r;
  if (argv.empty()) return r;
  namespace fs = std::filesystem;
  const fs::path tmp = fs::temp_directory_path();
  std::string out_path = (tmp / "epinet-test-out-XXXXXX").string();
  std::string err_path = (tmp / "epinet-test-err-XXXXXX").string();
  const int out_fd = ::mkstemp(out_path.data());
  const int err_fd = ::mkstemp(err_path.data());
  if (out_fd < 0 || err_fd < 0) throw std::runtime_error("cannot create a temporary file");

  std::vector<std::string> entries;
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e;
    bool replaced = false;
    for (const std::string& add : env)
      replaced = replaced || entry.compare(0, add.find('=') + 1, add, 0, add.find('=') + 1) == 0;
    if (!replaced) entries.push_back(entry);
  }
  entries.insert(entries.end(), env.begin(), env.end());
  std::vector<char*> envp, args;
  for (std::string& e : entries) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::vector<std::string> argv_copy = argv;
  for (std::string& a : argv_copy) args.push_back(a.data());
  args.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out_fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err_fd, STDERR_FILENO);
  if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  pid_t pid = -1;
  const int rc = argv[0].find('/') == std::string::npos
                     ? ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), envp.data())
                     : ::posix_spawn(&pid, args[0], &actions, nullptr, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  ::close(out_fd);
  ::close(err_fd);
  if (rc == 0) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0)
      if (errno != EINTR) return r;
    r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  r.out = ReadWhole(out_path);
  r.err = ReadWhole(err_path);
  std::error_code ec;
  fs::remove(out_path, ec);
  fs::remove(err_path, ec);
  return r;
}

// Run(argv) with argv = [program] + Words(args).
inline Completed RunWords(const std::string& program, const std::string& args, const std::string& cwd = "",
                          const std::vector<std::string>& env = {}) {
  std::vector<std::string> argv{program};
  for (std::string& w : Words(args)) argv.push_back(std::move(w));
  return Run(argv, cwd, env);
}

}  // namespace testing_support
