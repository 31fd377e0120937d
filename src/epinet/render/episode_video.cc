#include "epinet/render/episode_video.h"

#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <regex>

#include "epinet/core/error.h"
#include "epinet/core/io.h"
#include "epinet/render/overlay.h"
#include "epinet/render/png_io.h"

namespace epinet::render {
namespace {

namespace fs = std::filesystem;

// The nearest existing ancestor of `p` must be a directory in which a file can be created
// (probed with a temporary file that is removed at once: access() says yes to root even on
// /proc or a read-only mount); `p` itself, if it exists, must be such a directory.
void CheckCreatableDirectory(const std::string& what, const fs::path& p) {
  std::error_code ec;
  if (fs::is_symlink(p, ec))
    throw ConfigError(what + " " + p.string() + " is a symbolic link; refusing to write through it (name its target)");
  const fs::path abs = fs::absolute(p, ec);
  fs::path dir = abs;
  while (!dir.empty() && !fs::exists(dir, ec)) {
    if (dir == dir.parent_path()) break;
    dir = dir.parent_path();
  }
  if (!fs::is_directory(dir, ec)) {
    if (dir == abs) throw ConfigError(what + " " + p.string() + " exists and is not a directory");
    throw ConfigError("cannot create " + what + " " + p.string() + " (" + dir.string() + " is not a directory)");
  }
  std::string probe = (dir / ".epinet-write-probe-XXXXXX").string();
  const int fd = ::mkstemp(probe.data());
  if (fd < 0) {
    if (dir == abs) throw ConfigError(what + " " + p.string() + " is not writable");
    throw ConfigError("cannot create " + what + " " + p.string() + " (" + dir.string() + " is not writable)");
  }
  ::close(fd);
  ::unlink(probe.c_str());
}

std::string FrameName(long long i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%06lld.png", i);
  return buf;
}

}  // namespace

void CheckOutputs(const OutputSettings& out, int width, int height) {
  if (!(out.fps >= 1) || !std::isfinite(out.fps) || out.fps > 1000)
    throw ConfigError("--fps must lie in [1, 1000], got " + Format("%g", out.fps));
  if (out.video_path.empty() && out.frames_dir.empty())
    throw ConfigError("nothing to write: give an MP4 path (--out) or a frames directory (--frames)");
  if (!out.video_path.empty()) {
    const fs::path v(out.video_path);
    if (v.extension() != ".mp4") throw ConfigError("--out must name an .mp4 file, got " + out.video_path);
    std::error_code ec;
    if (fs::is_directory(v, ec)) throw ConfigError("--out " + out.video_path + " is a directory");
    if (fs::exists(v, ec) && ::access(v.c_str(), W_OK) != 0)
      throw ConfigError("--out " + out.video_path + " exists and is not writable");
    CheckCreatableDirectory("video directory", v.has_parent_path() ? v.parent_path() : fs::path("."));
    if (width % 2 || height % 2)
      throw ConfigError("H.264 video (yuv420p) needs an even frame size, got " + std::to_string(width) + "x" +
                        std::to_string(height) + " (PNG frames alone accept any size)");
    if (FindExecutable(out.video.ffmpeg).empty())
      throw ConfigError("ffmpeg not found on PATH: install it (apt-get install ffmpeg) for MP4 output, or write "
                        "PNG frames only with --frames DIR and no --out");
  }
  if (!out.frames_dir.empty()) CheckCreatableDirectory("frames directory", out.frames_dir);
}

RenderStats RenderEpisodes(EpisodeRenderer& renderer, const std::vector<RecordedEpisode>& episodes,
                           const OutputSettings& out, const std::vector<TitleCard>& cards) {
  const auto t0 = std::chrono::steady_clock::now();
  const RenderSettings& rs = renderer.settings();
  std::unique_ptr<VideoWriter> video;
  if (!out.video_path.empty()) {
    const fs::path v(out.video_path);
    if (v.has_parent_path()) EnsureDirectory(v.parent_path().string());
    video = std::make_unique<VideoWriter>(out.video_path, rs.width, rs.height, out.fps, out.video);
  }
  if (!out.frames_dir.empty()) {
    EnsureDirectory(out.frames_dir);
    static const std::regex stale("frame_[0-9]{6}\\.png");
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out.frames_dir, ec))
      if (e.is_regular_file() && std::regex_match(e.path().filename().string(), stale)) fs::remove(e.path(), ec);
  }

  RenderStats st;
  long long total_frames = 0;
  auto emit = [&](const Image& img) {
    if (video) video->Write(img);
    if (!out.frames_dir.empty()) WritePng(out.frames_dir + "/" + FrameName(st.frames), img, out.png_compression);
    ++st.frames;
    if (out.progress) out.progress(st.frames, total_frames);
  };
  const long long card_frames =
      out.title_cards ? std::max<long long>(1, std::llround(out.title_card_s * out.fps)) : 0;
  for (const RecordedEpisode& ep : episodes) total_frames += card_frames + static_cast<long long>(ep.frames.size());
  for (size_t e = 0; e < episodes.size(); ++e) {
    const RecordedEpisode& ep = episodes[e];
    if (card_frames > 0) {
      const TitleCard card = e < cards.size() ? cards[e] : TitleCard{ep.title, ""};
      const Image& img = renderer.RenderTitleCard(card.title, card.subtitle);
      for (long long c = 0; c < card_frames; ++c) emit(img);
      st.card_frames += card_frames;
    }
    const double scale = EpisodeXScale(ep);
    for (size_t i = 0; i < ep.frames.size(); ++i) emit(renderer.RenderFrame(ep, i, scale));
  }
  if (video) video->Close();
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

}  // namespace epinet::render
