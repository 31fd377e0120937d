// `epinet render` (built with EPINET_RENDER): episodes of the MuJoCo plant to MP4 / PNG frames.
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "epinet/cli/commands.h"
#include "epinet/plants/registry.h"
#include "epinet/core/format.h"
#include "epinet/core/progress.h"
#include "epinet/setup/settings.h"
#include "epinet/mujoco/model.h"
#include "epinet/jobs/render_job.h"

namespace epinet {
namespace {

struct RenderFlags {
  render::RenderJobSettings job;
  std::string episodes = "policy", lesion, out, frames;
  std::optional<long long> seed;
  bool no_overlays = false, no_skybox = false, quiet = false;
  CLI::Option* theta0 = nullptr;
};

int DoRender(RenderFlags& f) {
  RouteMujocoWarningsToStderr();
  render::RenderJobSettings& job = f.job;
  if (f.seed) {
    if (*f.seed < 0) throw ConfigError("--seed must be non-negative");
    job.seed = static_cast<std::uint64_t>(*f.seed);
  }
  job.learning = f.episodes == "learning";
  job.theta0_set = f.theta0 && f.theta0->count() > 0;
  if (!f.lesion.empty()) job.lesion = render::ParseUnitList(f.lesion);
  job.render.overlays = !f.no_overlays;
  job.render.skybox = !f.no_skybox;
  job.out.frames_dir = f.frames;
  job.out.video_path = f.out;
  render::ResolvePolicyDefaults(job);  // the plant (and model) of --policy
  if (f.out.empty() && f.frames.empty()) {
    std::string name = job.plant + (job.learning ? "-learning" : "");
    if (!job.lesion.empty()) name += "-lesion";
    job.out.video_path = "renders/" + name + ".mp4";
  }
  ProgressBar bar("render", 0, "frames", !f.quiet);
  job.out.progress = [&bar](long long done, long long total) { bar.Update(done, total, ""); };
  const render::RenderJobResult r = render::RunRenderJob(job);
  bar.Finish();
  if (!f.quiet) {
    const double fps = r.stats.seconds > 0 ? r.stats.frames / r.stats.seconds : 0.0;
    std::printf("epinet render: %s, %s\n", job.plant.c_str(), r.policy_source.c_str());
    std::printf("  episodes   %d (%.1f s simulated), %lld frames at %dx%d, %g fps%s\n", r.episodes, r.simulated_s,
                r.stats.frames, job.render.width, job.render.height, job.out.fps,
                r.stats.card_frames ? (" incl. " + std::to_string(r.stats.card_frames) + " title-card frames").c_str()
                                    : "");
    if (!job.out.video_path.empty()) std::printf("  video      %s\n", job.out.video_path.c_str());
    if (!job.out.frames_dir.empty()) std::printf("  frames     %s/frame_NNNNNN.png\n", job.out.frames_dir.c_str());
    std::printf("  time       %.2f s rendering (%.0f frames/s)\n", r.stats.seconds, fps);
  }
  return 0;
}

}  // namespace

Subcommand AddRenderCommand(CLI::App& app) {
  auto f = std::make_shared<RenderFlags>();
  CLI::App* c = app.add_subcommand(
      "render",
      "Render episodes of the MuJoCo plant headless (OSMesa) to an MP4 and/or PNG frames: a learned policy\n"
      "(from --policy, or learned first on the linear model), lesioned networks, or every learning episode.");
  std::string durations;
  for (const PlantSpec* p : Plants())
    durations += (durations.empty() ? "" : ", ") + Format("%g s ", p->render_seconds()) + p->name();
  c->add_option("--plant", f->job.plant,
                PlantChoicesHelp() + " (default: the plant of --policy, else " + DefaultStudyPlant().name() + ")")
      ->check(CLI::IsMember(PlantNames()));
  c->add_option("--model", f->job.model,
                "MJCF model (default: the model --policy was learned on, else models/PLANT.xml)");
  c->add_option("--policy", f->job.policy,
                "result.json of `epinet learn` (its config.json/problem.json beside it give n and b); "
                "default: learn first on the linear model");
  c->add_option("--config", f->job.config, "JSON settings for learning first (as epinet learn --config; default: none)");
  AddSetOption(c, f->job.sets);
  c->add_option("--seed", f->seed, "random seed when learning first" + KeyDefault("seed"));
  f->theta0 = c->add_option("--theta0", f->job.theta0_deg,
                            "start angle in degrees of the plant's task start (the cart-pole's theta0); plant " +
                                std::string(AnyModelPlant().name()) +
                                ": the first mapped hinge's start (default: the task's start scaled to 1 deg / 1 cm)")
                  ->capture_default_str();
  c->add_option("--episodes", f->episodes,
                "policy: one episode of the (learned) policy; learning: every learning episode W_0, W_1, ... "
                "to convergence, back to back, with a title card each")
      ->check(CLI::IsMember({"policy", "learning"}))
      ->capture_default_str();
  c->add_option("--lesion", f->lesion, "lesioned units, e.g. 2,5 (columns of b zeroed; drawn grey; default: none)");
  c->add_option("--lesion-at", f->job.lesion_at,
                "render: lesion only the rendered episodes; K or converged: the learner runs on the lesioned "
                "plant from episode K / after convergence (paper III-C)")
      ->capture_default_str();
  c->add_option("--camera", f->job.render.camera,
                "auto (framed to the motion), free (MuJoCo's default) or a camera of the model (e.g. fixed)")
      ->capture_default_str();
  c->add_option("--width", f->job.render.width, "frame width in pixels")->capture_default_str();
  c->add_option("--height", f->job.render.height, "frame height in pixels")->capture_default_str();
  c->add_option("--fps", f->job.out.fps, "frames per second of simulated time (and of the video)")
      ->capture_default_str();
  c->add_option("--duration", f->job.duration_s, "simulated seconds per episode (default " + durations + ")");
  c->add_option("--frames", f->frames, "also write PNG frames DIR/frame_000000.png, ... (old ones are replaced; default: none)");
  c->add_option("--out", f->out,
                "MP4 file (H.264, yuv420p; needs ffmpeg). Default renders/PLANT[-learning][-lesion].mp4, "
                "or none when only --frames is given");
  c->add_flag("--shadows", f->job.render.shadows, "render shadows (slower)");
  c->add_flag("--reflections", f->job.render.reflections, "render reflections (slower)");
  c->add_option("--multisamples", f->job.render.multisamples, "MSAA samples (0 = off, fastest)")
      ->capture_default_str();
  c->add_flag("--no-skybox", f->no_skybox, "black background instead of the model's skybox (faster)");
  c->add_flag("--no-overlays", f->no_overlays, "the scene only: no text, bars, target or path");
  c->add_option("--preset", f->job.out.video.preset, "libx264 preset")
      ->check(CLI::IsMember({"ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower",
                             "veryslow", "placebo"}))
      ->capture_default_str();
  c->add_option("--crf", f->job.out.video.crf, "libx264 quality (0 lossless ... 51)")
      ->check(CLI::Range(0, 51))
      ->capture_default_str();
  c->add_flag("--quiet", f->quiet, "print nothing on success");
  return {c, [f] { return DoRender(*f); }};
}

}  // namespace epinet
