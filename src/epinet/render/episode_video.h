// Episodes → outputs: frames rendered by an EpisodeRenderer go to an MP4 (ffmpeg pipe) and/or
// numbered PNG files, optionally with a title card before each episode (`--episodes learning`).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "epinet/render/episode_renderer.h"
#include "epinet/render/video_writer.h"

namespace epinet::render {

struct OutputSettings {
  std::string video_path;  // "" = no MP4
  std::string frames_dir;  // "" = no PNG frames; else DIR/frame_000000.png, … (created)
  double fps = 30.0;       // frame rate of the video = rate the episodes were recorded at
  bool title_cards = false;
  double title_card_s = 1.2;  // duration of each title card
  VideoOptions video;
  int png_compression = 1;
  // Called after each frame written with (frames done, frames in all) (a progress bar).
  std::function<void(long long, long long)> progress;
};

// A title card's text for one episode (used when title_cards is set).
struct TitleCard {
  std::string title, subtitle;
};

struct RenderStats {
  long long frames = 0;       // frames in the video / PNG files written (title cards included)
  long long card_frames = 0;  // of which title-card frames
  double seconds = 0.0;       // wall time
};

// Checks outputs before any work: the video's directory exists or can be created and is
// writable, its name ends in .mp4, ffmpeg is on PATH; the same for the frames directory.
// @throws ConfigError with a one-line message; nothing is created.
void CheckOutputs(const OutputSettings& out, int width, int height);

// Renders every frame of `episodes` (each preceded by its card when out.title_cards; `cards`
// may be shorter than `episodes`, missing ones use the episode's title). Stale frame_*.png
// files in frames_dir are removed first so the directory holds exactly this render.
// @throws std::runtime_error if a file cannot be written or ffmpeg fails; the MP4 appears only
// when complete.
RenderStats RenderEpisodes(EpisodeRenderer& renderer, const std::vector<RecordedEpisode>& episodes,
                           const OutputSettings& out, const std::vector<TitleCard>& cards = {});

}  // namespace epinet::render
