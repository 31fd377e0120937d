// `epinet render`: produce the episodes to show — a learned policy (from an `epinet learn`
// result.json, or learned first on the paper's linear model), optionally lesioned, or every
// learning episode W_0, W_1, … back to back — by running them on the MuJoCo plant with
// frames recorded from the substeps, then render them to MP4 and/or PNG frames.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "epinet/render/episode_renderer.h"
#include "epinet/render/episode_video.h"

namespace epinet::render {

struct RenderJobSettings {
  std::string plant;                // a registered plant; "" = the policy's, else DefaultStudyPlant()
  std::string model;                // MJCF; "" = the policy's MuJoCo model, else models/<plant>.xml
  std::string config;               // JSON settings for learning (as `epinet learn --config`)
  std::vector<std::string> sets;    // KEY=VALUE settings on top of it (as `epinet learn --set`)
  std::optional<std::uint64_t> seed;
  std::string policy;               // result.json of `epinet learn`; "" = learn first
  double theta0_deg = 5.0;          // start amplitude of the plant's task start (the cart-pole's θ0, deg)
  bool theta0_set = false;          // --theta0 given (the generic plant then starts its first hinge there)
  bool learning = false;            // render every learning episode W_k (title card each)
  std::vector<int> lesion;          // lesioned units (columns of b zeroed)
  // When the lesion happens: "render" (only in the rendered episodes: the policy is used as
  // learned), an episode index K or "converged" (the learner runs on the lesioned plant from
  // then on, paper §III-C; needs learning, i.e. no --policy).
  std::string lesion_at = "render";
  double duration_s = 0.0;          // simulated seconds per episode; 0 = the plant's (PlantSpec::render_seconds)
  RenderSettings render;
  OutputSettings out;
};

struct RenderJobResult {
  RenderStats stats;
  int episodes = 0;
  double simulated_s = 0.0;
  std::string policy_source;  // e.g. "learned on the linear model (9 episodes, converged)"
};

// Fills what the policy knows: with --policy, an empty `plant` becomes the policy's plant and
// an empty `model` the MJCF it was learned on (a MuJoCo run with its own model), both from the
// config.json beside it; without one, an empty plant is the cart-pole. Idempotent.
// @throws ConfigError when the policy or its config.json cannot be read, or `plant` is given
// and is not the policy's (the message names both).
void ResolvePolicyDefaults(RenderJobSettings& job);

// Validates everything (plant, model, camera, sizes, lesion units, output paths, ffmpeg)
// before any learning, simulation or file output.  @throws ConfigError with a one-line message.
RenderJobResult RunRenderJob(const RenderJobSettings& job);

// "2,5" → {2, 5}.  @throws ConfigError for anything but comma-separated non-negative integers.
std::vector<int> ParseUnitList(const std::string& text);

}  // namespace epinet::render
