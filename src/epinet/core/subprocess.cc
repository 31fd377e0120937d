#include "epinet/core/subprocess.h"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "epinet/core/error.h"
#include "epinet/core/paths.h"

extern char** environ;

namespace epinet {

namespace {

enum class Streams { kInherit, kMerged, kSeparate };

// Reads the pipes `fds` (−1: none) to their ends into `outs`, both at once (a child that fills one
// pipe while we wait on the other would otherwise block).
void Drain(int fds[2], std::string* outs[2]) {
  for (;;) {
    pollfd p[2];
    int n = 0, which[2];
    for (int k = 0; k < 2; ++k)
      if (fds[k] >= 0) {
        p[n] = {fds[k], POLLIN, 0};
        which[n++] = k;
      }
    if (n == 0) return;
    if (::poll(p, static_cast<nfds_t>(n), -1) < 0) {
      if (errno == EINTR) continue;
      return;
    }
    for (int j = 0; j < n; ++j) {
      if (!(p[j].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const int k = which[j];
      char buf[4096];
      const ssize_t got = ::read(fds[k], buf, sizeof buf);
      if (got > 0) {
        outs[k]->append(buf, static_cast<size_t>(got));
      } else if (got == 0 || errno != EINTR) {
        ::close(fds[k]);
        fds[k] = -1;
      }
    }
  }
}

ProcessResult Run(const std::vector<std::string>& args, Streams streams, const ProcessOptions& options) {
  ProcessResult r;
  if (args.empty()) {
    r.error = "no program given";
    return r;
  }
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // The environment: ours, with the entries of options.env added or replacing ours.
  std::vector<std::string> entries;
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e;
    bool replaced = false;
    for (const std::string& add : options.env) {
      const size_t eq = add.find('=') + 1;
      replaced = replaced || entry.compare(0, eq, add, 0, eq) == 0;
    }
    if (!replaced) entries.push_back(entry);
  }
  entries.insert(entries.end(), options.env.begin(), options.env.end());
  std::vector<char*> envp;
  for (const std::string& e : entries) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);

  const int pipes = streams == Streams::kInherit ? 0 : streams == Streams::kMerged ? 1 : 2;
  int fds[2][2] = {{-1, -1}, {-1, -1}};
  const auto close_all = [&] {
    for (auto& f : fds)
      for (int& d : f)
        if (d >= 0) ::close(d), d = -1;
  };
  for (int k = 0; k < pipes; ++k)
    if (::pipe2(fds[k], O_CLOEXEC) != 0) {
      r.error = std::string("pipe: ") + std::strerror(errno);
      close_all();
      return r;
    }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (pipes >= 1) {
    posix_spawn_file_actions_adddup2(&fa, fds[0][1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&fa, fds[pipes - 1][1], STDERR_FILENO);
  }
  if (!options.cwd.empty()) posix_spawn_file_actions_addchdir_np(&fa, options.cwd.c_str());
  pid_t pid = -1;
  const int rc = ::posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  for (auto& f : fds)
    if (f[1] >= 0) ::close(f[1]), f[1] = -1;
  if (rc != 0) {
    close_all();
    r.error = "cannot run " + args[0] + ": " + std::strerror(rc);
    return r;
  }
  r.started = true;
  int read_fds[2] = {fds[0][0], fds[1][0]};
  std::string* outs[2] = {&r.output, &r.error_output};
  Drain(read_fds, outs);
  int status = 0;
  struct rusage usage {};
  while (::wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  r.max_rss_kb = usage.ru_maxrss;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  if (r.exit_code == 127 && r.output.empty() && r.error_output.empty()) r.error = "cannot run " + args[0];
  return r;
}

}  // namespace

ProcessResult RunProcess(const std::vector<std::string>& args, bool capture) {
  return Run(args, capture ? Streams::kMerged : Streams::kInherit, {});
}

ProcessResult RunProcessSeparate(const std::vector<std::string>& args, const ProcessOptions& options) {
  return Run(args, Streams::kSeparate, options);
}

std::string LastLine(const std::string& output) {
  const size_t end = output.find_last_not_of(" \r\n");
  if (end == std::string::npos) return "";
  const size_t nl = output.rfind('\n', end);
  const size_t begin = nl == std::string::npos ? 0 : nl + 1;
  return output.substr(begin, end + 1 - begin);
}

std::string RunScript(const std::string& name, const std::string& dir) {
  std::string script;
  try {
    script = ScriptFile(name);
  } catch (const ConfigError& e) {
    return e.what();
  }
  const ProcessResult r = RunProcess({PythonInterpreter(), script, dir}, /*capture=*/true);
  if (!r.started) return r.error + " (./setup.sh installs Python 3)";
  if (r.exit_code != 0) {
    const std::string last = LastLine(r.output);
    return last.empty() ? "scripts/" + name + " exited with status " + std::to_string(r.exit_code) : last;
  }
  std::fputs(r.output.c_str(), stderr);
  return "";
}

}  // namespace epinet
