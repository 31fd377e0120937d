// MP4 (H.264, yuv420p) through a pipe into ffmpeg (docs/method.md §7):
//   ffmpeg -f rawvideo -pix_fmt rgb24 -s WxH -r F -i - -c:v libx264 -pix_fmt yuv420p OUT
// Frames are written top-down (already flipped). The file appears atomically: ffmpeg writes a
// temporary file that is renamed over OUT when Close() succeeds.
#pragma once

#include <sys/types.h>

#include <string>

#include "epinet/render/image.h"

namespace epinet::render {

struct VideoOptions {
  std::string ffmpeg = "ffmpeg";  // executable, looked up on PATH unless it contains a '/'
  std::string preset = "veryfast";  // libx264 preset (speed vs size)
  int crf = 20;                   // libx264 constant rate factor (0 lossless … 51 worst)
};

// The full path of `name` on PATH (or `name` itself if it contains '/' and is executable);
// "" if not found.
std::string FindExecutable(const std::string& name);

class VideoWriter {
 public:
  // Starts ffmpeg.  @throws std::invalid_argument for a non-positive size or fps, or an odd
  // width/height (yuv420p needs even sizes); std::runtime_error if ffmpeg is not found (the
  // message says so and that PNG frames work without it) or cannot be started.
  VideoWriter(const std::string& path, int width, int height, double fps, const VideoOptions& opt = {});
  ~VideoWriter();  // abandons an unfinished video: kills ffmpeg, removes the temporary file
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // @throws std::invalid_argument on a size mismatch; std::runtime_error if ffmpeg has died
  // (with the end of its error output).
  void Write(const Image& frame);
  // Finishes the stream, waits for ffmpeg and moves the file into place.
  // @throws std::runtime_error if ffmpeg failed.
  void Close();
  int frames_written() const { return frames_; }

 private:
  std::string FfmpegLog() const;
  void Abandon();

  std::string path_, tmp_path_, log_path_;
  int width_ = 0, height_ = 0;
  int fd_ = -1;  // write end of the pipe into ffmpeg's stdin
  pid_t pid_ = -1;
  int frames_ = 0;
};

}  // namespace epinet::render
