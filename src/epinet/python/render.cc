// epinet.linearize (RunLinearize + LinearizeReportJson, jobs/linearize_job.h) and
// epinet.render_frames (RunRenderJob, jobs/render_job.h, with PNG frames in a temporary
// directory read back as one (N, H, W, 3) uint8 array). Keyword names are the command line's
// flags (--duration → duration, --theta0 → theta0, --lesion-at → lesion_at, --no-overlays →
// overlays=False); the earlier names seconds and theta0_deg stay as aliases.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <limits>

#include "epinet/core/error.h"
#include "epinet/core/io.h"
#include "epinet/jobs/linearize_job.h"
#include "epinet/mujoco/model.h"
#include "epinet/plants/registry.h"
#include "epinet/python/bindings.h"
#include "epinet/python/common.h"
#ifdef EPINET_WITH_RENDER
#include "epinet/jobs/render_job.h"
#include "epinet/render/png_io.h"
#endif

namespace epinet::python {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> Names(const Args& a, const std::string& key) {
  std::vector<std::string> out;
  const py::object v = a.Get(key);
  if (v.is_none()) return out;
  if (PyUnicode_Check(v.ptr()) || !py::isinstance<py::iterable>(v))
    throw py::type_error(a.function() + "(): " + a.Spelled(key) + " must be a list of names");
  for (auto item : v) {
    if (!PyUnicode_Check(item.ptr()))
      throw py::type_error(a.function() + "(): " + a.Spelled(key) + " must be a list of names, got " +
                           py::repr(item).cast<std::string>());
    out.push_back(item.cast<std::string>());
  }
  return out;
}

py::object Linearize(const py::args& args, const py::kwargs& kwargs) {
  const Args a("linearize", args, kwargs, {"model", "dt", "plant", "joints", "actuators", "eps"});
  const std::vector<std::string> j = Names(a, "joints"), act = Names(a, "actuators");
  const double dt = a.Number("dt", 0.1);
  if (!(dt > 0)) throw ConfigError("linearize(): dt must be positive, got " + std::to_string(dt));
  const double eps = a.Number("eps", kLinearizeEps);
  if (!(eps > 0) || eps > 1e-2)
    throw ConfigError("linearize(): eps must lie in (0, 0.01] (a finite-difference step), got " + std::to_string(eps));
  const std::string plant = a.Str("plant").value_or(DefaultStudyPlant().name());
  std::string path = a.Has("model") ? ModelPath(*a.Path("model")) : std::string();
  nlohmann::json out;
  {
    py::gil_scoped_release release;
    if (path.empty()) path = FindPlant(plant).DefaultModelPath();
    if (path.empty()) throw ConfigError("linearize(plant=\"" + plant + "\") needs model=");
    out = LinearizeReportJson(RunLinearize(path, j, act, dt, eps));
  }
  EmitWarnings();
  return FromJson(out, true);
}

#ifdef EPINET_WITH_RENDER
// A message of the render job with its command-line flags (--duration, --lesion-at, …) as the
// keywords the caller used.
std::string AsKeywords(std::string msg, const Args& a) {
  static const std::vector<std::pair<std::string, std::string>> kFlags = {
      {"--lesion-at", "lesion_at"}, {"--duration", "duration"}, {"--theta0", "theta0"}, {"--episodes", "episodes"},
      {"--lesion", "lesion"},       {"--camera", "camera"},     {"--width", "width"},   {"--height", "height"},
      {"--fps", "fps"},             {"--policy", "policy"},     {"--model", "model"},   {"--config", "config"},
      {"--plant", "plant"},         {"--seed", "seed"},         {"--multisamples", "multisamples"}};
  for (const auto& [flag, name] : kFlags)
    for (size_t at = msg.find(flag); at != std::string::npos; at = msg.find(flag, at)) {
      const size_t end = at + flag.size();
      if (end < msg.size() && (std::isalnum(static_cast<unsigned char>(msg[end])) || msg[end] == '-')) {
        at = end;  // a longer flag (--lesion-at when looking for --lesion)
        continue;
      }
      const std::string kw = a.Spelled(name);
      msg.replace(at, flag.size(), kw);
      at += kw.size();
    }
  return msg;
}

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "epinet-frames-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("cannot create a temporary directory");
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

py::array_t<std::uint8_t> RenderFrames(const py::args& args, const py::kwargs& kwargs) {
  const Args a("render_frames", args, kwargs,
               {"plant", "policy", "width", "height", "duration", "fps", "theta0", "lesion", "camera", "model",
                "config", "seed", "episodes", "lesion_at", "overlays", "skybox", "shadows", "reflections",
                "multisamples"},
               {{"seconds", "duration"}, {"theta0_deg", "theta0"}});
  render::RenderJobSettings job;
  TempDir tmp;
  std::shared_ptr<const PyLearnResult> res;
  const py::object policy = a.Get("policy");
  if (py::isinstance<PyLearnResult>(policy)) {
    res = std::make_shared<PyLearnResult>(policy.cast<const PyLearnResult&>());
    job.plant = res->r().problem.settings.plant;
  } else if (!policy.is_none()) {
    fs::path p = *a.Path("policy");
    std::error_code ec;
    if (fs::is_directory(p, ec)) p /= "result.json";
    job.policy = p.string();
  }
  if (auto plant = a.Str("plant")) job.plant = *plant;
  if (a.Has("model")) job.model = ModelPath(*a.Path("model"));
  if (a.Has("config")) {
    // As `epinet render --config`: a JSON file; a dict is written to one.
    const py::object config = a.Get("config");
    if (py::isinstance<py::dict>(config)) {
      job.config = (tmp.path / "config.json").string();
      WriteFileAtomic(job.config, ToJson(config, "config").dump(2) + "\n");
    } else {
      job.config = *a.Path("config");
    }
  }
  if (auto seed = a.Int("seed", 0, std::numeric_limits<long long>::max())) job.seed = static_cast<std::uint64_t>(*seed);
  job.lesion = ToIndexList(a.Get("lesion"), "lesion");
  if (auto at = a.Get("lesion_at"); !at.is_none()) {
    if (PyUnicode_Check(at.ptr()))
      job.lesion_at = at.cast<std::string>();
    else
      job.lesion_at = std::to_string(*a.Int("lesion_at", 0, 1000000));
  }
  if (auto theta0 = a.Number("theta0")) {
    job.theta0_deg = *theta0;
    job.theta0_set = true;
  }
  job.duration_s = a.Number("duration", 2.0);
  if (!(job.duration_s > 0)) throw ConfigError("render_frames(): " + a.Spelled("duration") + " must be positive");
  const std::string episodes = a.Str("episodes").value_or("policy");
  if (episodes != "policy" && episodes != "learning")
    throw ConfigError("render_frames(): episodes must be \"policy\" or \"learning\", got \"" + episodes + "\"");
  job.learning = episodes == "learning";
  job.render.width = static_cast<int>(a.Int("width", 1, render::kMaxFrameSize).value_or(160));
  job.render.height = static_cast<int>(a.Int("height", 1, render::kMaxFrameSize).value_or(120));
  job.render.camera = a.Str("camera").value_or("auto");
  job.render.overlays = a.Bool("overlays").value_or(true);
  job.render.skybox = a.Bool("skybox").value_or(true);
  job.render.shadows = a.Bool("shadows").value_or(false);
  job.render.reflections = a.Bool("reflections").value_or(false);
  job.render.multisamples = static_cast<int>(a.Int("multisamples", 0, 16).value_or(0));
  job.out.fps = a.Number("fps", 30.0);
  if (!(job.out.fps > 0)) throw ConfigError("render_frames(): fps must be positive");
  job.out.frames_dir = (tmp.path / "frames").string();

  std::vector<render::Image> images;
  {
    py::gil_scoped_release release;
    if (res) {  // the policy as `epinet render --policy` reads it: the files of `epinet learn --out`
      // The directory name is the overlay title ("policy result"), as `epinet render --policy result/result.json`.
      const std::string dir = (tmp.path / "result").string();
      res->WriteTo(dir);
      job.policy = dir + "/result.json";
    }
    try {
      render::RunRenderJob(job);
    } catch (const ConfigError& e) {
      py::gil_scoped_acquire acquire;  // Args reads Python objects
      throw ConfigError("render_frames(): " + AsKeywords(e.what(), a));
    }
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(job.out.frames_dir))
      if (e.path().extension() == ".png") files.push_back(e.path());
    std::sort(files.begin(), files.end());  // frame_000000.png, frame_000001.png, …
    for (const fs::path& f : files) images.push_back(render::ReadPng(f.string()));
  }
  EmitWarnings();
  const int width = job.render.width, height = job.render.height;
  const py::ssize_t N = static_cast<py::ssize_t>(images.size());
  py::array_t<std::uint8_t> out({N, static_cast<py::ssize_t>(height), static_cast<py::ssize_t>(width), py::ssize_t{3}});
  std::uint8_t* dst = out.mutable_data();
  const size_t frame = static_cast<size_t>(width) * height * 3;
  for (py::ssize_t i = 0; i < N; ++i) std::copy(images[i].rgb.begin(), images[i].rgb.end(), dst + i * frame);
  return out;
}
#endif

}  // namespace

void RegisterRender(py::module_& m) {
  m.def("linearize", &Linearize,
        R"doc(linearize(model=None, dt=0.1, plant="cartpole", joints=None, actuators=None, eps=1e-6) -> dict

MuJoCo's linearisations of a model next to the paper's equations, as `epinet linearize`.

model      MJCF file (str or os.PathLike, relative to the working directory) or a shipped model by
           name ("cartpole"); default: the plant's shipped model
dt         control period (s; a whole number of the model's timesteps)
eps        finite-difference step, in (0, 0.01]
Returns a dict: A_c, B_c, A_d_mujoco, B_d_mujoco, A_d_zoh, B_d_zoh, A_d_euler, B_d_euler
(ndarrays), rho, rel_diff, joints, actuators and, for a recognised structure, "paper".)doc");

#ifdef EPINET_WITH_RENDER
  m.def("render_frames", &RenderFrames,
        R"doc(render_frames(plant=None, policy=None, width=160, height=120, duration=2.0, fps=30.0, theta0=None, lesion=None, camera="auto", model=None, config=None, seed=None, episodes="policy", lesion_at="render", overlays=True, skybox=True, shadows=False, reflections=False, multisamples=0) -> ndarray

Render episodes on the MuJoCo plant headless (OSMesa), as `epinet render --frames`; the keywords
are its flags (seconds= and theta0_deg= are accepted for duration= and theta0=).

policy     a LearnResult, a result.json of `epinet learn` (or its directory), or None to learn
           first on the linear model (config, seed as `epinet render`)
duration   simulated seconds per episode; fps: frames per simulated second
theta0     start angle (deg) of the plant's task start (the cart-pole's theta0)
episodes   "policy" (one episode of the policy) or "learning" (every learning episode W_0, W_1, ...)
lesion, lesion_at   lesioned units, and when: "render", an episode K or "converged"
overlays   False: the scene only (no text, bars, target or path); the text scales with the frame
Returns an ndarray (N, height, width, 3) of uint8.)doc");
#endif
}

}  // namespace epinet::python
