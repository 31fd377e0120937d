#include "epinet/render/video_writer.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

extern char** environ;

namespace epinet::render {
namespace {

bool IsExecutableFile(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0;
}

std::string FormatFps(double fps) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", fps);
  return buf;
}

// write() with SIGPIPE blocked for this thread, so a dead ffmpeg gives EPIPE instead of
// killing the process; a SIGPIPE raised meanwhile is consumed before unblocking.
bool WriteAll(int fd, const std::uint8_t* data, size_t n) {
  sigset_t pipe_set, old_set;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old_set);
  bool ok = true;
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      ok = false;
      break;
    }
    data += w;
    n -= static_cast<size_t>(w);
  }
  if (!ok) {
    const timespec zero{0, 0};
    while (sigtimedwait(&pipe_set, nullptr, &zero) > 0) {
    }
  }
  pthread_sigmask(SIG_SETMASK, &old_set, nullptr);
  return ok;
}

}  // namespace

std::string FindExecutable(const std::string& name) {
  if (name.empty()) return "";
  if (name.find('/') != std::string::npos) return IsExecutableFile(name) ? name : "";
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string p = (dir.empty() ? "." : dir) + "/" + name;
    if (IsExecutableFile(p)) return p;
  }
  return "";
}

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps, const VideoOptions& opt)
    : path_(path), width_(width), height_(height) {
  if (width < 2 || height < 2 || width % 2 || height % 2)
    throw std::invalid_argument("video frame size must be even and at least 2x2 for H.264 yuv420p, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  if (!(fps > 0) || !std::isfinite(fps)) throw std::invalid_argument("video fps must be positive");
  const std::string exe = FindExecutable(opt.ffmpeg);
  if (exe.empty())
    throw std::runtime_error("ffmpeg not found (looked for \"" + opt.ffmpeg +
                             "\" on PATH): install it (apt-get install ffmpeg) for MP4 output; PNG frames "
                             "(--frames DIR) work without it");
  tmp_path_ = path + ".tmp." + std::to_string(::getpid()) + ".mp4";
  log_path_ = path + ".tmp." + std::to_string(::getpid()) + ".log";

  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  const int log_fd = ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw std::runtime_error("cannot write next to " + path + ": " + std::strerror(errno));
  }
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  const std::string rate = FormatFps(fps);
  const std::string crf = std::to_string(opt.crf);
  std::vector<std::string> args = {exe,       "-hide_banner", "-loglevel", "error",   "-nostdin", "-y",
                                   "-f",      "rawvideo",     "-pix_fmt",  "rgb24",   "-s",       size,
                                   "-r",      rate,           "-i",        "-",       "-c:v",     "libx264",
                                   "-preset", opt.preset,     "-crf",      crf,       "-pix_fmt", "yuv420p",
                                   "-movflags", "+faststart", "-f",        "mp4",
                                   // ffmpeg reads a leading "-" as an option and "NAME:" as a
                                   // protocol: the file: protocol makes any name a plain path.
                                   "file:" + std::filesystem::absolute(tmp_path_).string()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[0], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&fa, log_fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, log_fd, STDERR_FILENO);
  const int rc = posix_spawn(&pid_, exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(fds[0]);
  ::close(log_fd);
  if (rc != 0) {
    ::close(fds[1]);
    pid_ = -1;
    std::remove(log_path_.c_str());
    throw std::runtime_error("cannot start " + exe + ": " + std::strerror(rc));
  }
  fd_ = fds[1];
  // A pipe buffer of a whole frame or more (1 MiB is Linux's default limit for unprivileged
  // processes) saves most context switches between us and ffmpeg; failure is harmless.
  ::fcntl(fd_, F_SETPIPE_SZ, 1 << 20);
}

VideoWriter::~VideoWriter() {
  if (pid_ > 0) Abandon();
}

void VideoWriter::Abandon() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  pid_ = -1;
  std::remove(tmp_path_.c_str());
  std::remove(log_path_.c_str());
}

std::string VideoWriter::FfmpegLog() const {
  std::ifstream in(log_path_);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last.empty() ? "" : ": " + last;
}

void VideoWriter::Write(const Image& frame) {
  if (frame.width != width_ || frame.height != height_)
    throw std::invalid_argument("video frame is " + std::to_string(frame.width) + "x" +
                                std::to_string(frame.height) + ", expected " + std::to_string(width_) + "x" +
                                std::to_string(height_));
  if (fd_ < 0) throw std::runtime_error("video " + path_ + " is already closed");
  if (!WriteAll(fd_, frame.rgb.data(), frame.rgb.size())) {
    const std::string log = FfmpegLog();
    Abandon();
    throw std::runtime_error("ffmpeg stopped while writing " + path_ + log);
  }
  ++frames_;
}

void VideoWriter::Close() {
  if (pid_ < 0) return;
  ::close(fd_);
  fd_ = -1;
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  const std::string log = ok ? "" : FfmpegLog();
  std::remove(log_path_.c_str());
  if (!ok) {
    std::remove(tmp_path_.c_str());
    throw std::runtime_error("ffmpeg failed to encode " + path_ + log);
  }
  if (std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    std::remove(tmp_path_.c_str());
    throw std::runtime_error("cannot move the finished video into place at " + path_);
  }
}

}  // namespace epinet::render
