#include "epinet/core/subprocess.h"

#include <fcntl.h>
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

ProcessResult RunProcess(const std::vector<std::string>& args, bool capture) {
  ProcessResult r;
  if (args.empty()) {
    r.error = "no program given";
    return r;
  }
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int fds[2] = {-1, -1};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (capture) {
    if (::pipe2(fds, O_CLOEXEC) != 0) {
      r.error = std::string("pipe: ") + std::strerror(errno);
      posix_spawn_file_actions_destroy(&fa);
      return r;
    }
    posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&fa, fds[1], STDERR_FILENO);
  }
  pid_t pid = -1;
  const int rc = ::posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (capture) ::close(fds[1]);
  if (rc != 0) {
    if (capture) ::close(fds[0]);
    r.error = "cannot run " + args[0] + ": " + std::strerror(rc);
    return r;
  }
  r.started = true;
  if (capture) {
    char buf[4096];
    for (;;) {
      const ssize_t k = ::read(fds[0], buf, sizeof buf);
      if (k > 0) r.output.append(buf, static_cast<size_t>(k));
      else if (k == 0 || errno != EINTR) break;
    }
    ::close(fds[0]);
  }
  int status = 0;
  struct rusage usage {};
  while (::wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  r.max_rss_kb = usage.ru_maxrss;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  if (r.exit_code == 127 && r.output.empty()) r.error = "cannot run " + args[0];
  return r;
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
