// epinet.Plant (the learner's plant, stepped from NumPy) and epinet.Env (the same plant behind
// the Gymnasium API, without depending on Gymnasium).
//
// Env, for a plant of settings s with cost weights Q, R (docs/method.md §1):
//   action "network":  obs Ω = [Ψ; ν; x] (n'), action u (n):  Ω_{t+1} = f(Ω_t, u_t),
//                      reward_t = −(Ω_t'QΩ_t + u_t'Ru_t)  (the learner's c_t)
//   action "actuator": obs [Ψ; ν] (2m), action F (a actuator inputs, MuJoCo's ctrl), x = 0 held,
//                      reward_t = −Ω_t'QΩ_t  (R weighs u, which this mode bypasses)
//   terminated: the learner's cut (core CheckState: ‖Ω‖ not finite or beyond the divergence
//               bound, or the plant's fall rule); truncated: t reaches max_episode_steps (T).
//   reset(seed, options): Ω0 drawn from the run's initial-state distribution D with the env's
//               generator (seeded from the run's seed, reseeded by seed=), or options["state"],
//               or the task start options["theta0"].
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <sstream>

#include "epinet/backends/factory.h"
#include "epinet/backends/mujoco_backend.h"
#include "epinet/core/error.h"
#include "epinet/core/format.h"
#include "epinet/learning/learner_loop.h"
#include "epinet/mujoco/plant.h"
#include "epinet/python/bindings.h"
#include "epinet/python/common.h"
#include "epinet/setup/config_keys.h"
#ifdef EPINET_WITH_RENDER
#include "epinet/render/episode_renderer.h"
#endif

namespace epinet::python {
namespace {

using namespace pybind11::literals;
using nlohmann::json;

// ---- Plant ----------------------------------------------------------------------------------------

// The Plant of a learner run with its problem and backend (which must outlive it).
struct PyPlant {
  std::unique_ptr<PlantBackend> backend;
  Problem problem;
  std::unique_ptr<Plant> plant;
  std::vector<int> lesion;
  bool started = false;  // reset() since it was made or since its state stopped being finite

  double bound() const { return problem.settings.learner().divergence_bound; }
  std::string Name() const { return problem.settings.plant + "/" + ToString(problem.settings.backend); }
};

std::unique_ptr<PyPlant> MakePlant(const Settings& s) {
  auto p = std::make_unique<PyPlant>();
  py::gil_scoped_release release;
  p->backend = MakeBackend(s);
  Rng rng(s.seed);  // as RunLearn: b from the run's seed, then the backend completes the problem
  p->problem = BuildProblem(s, rng);
  p->backend->Prepare(p->problem);
  p->plant = p->backend->MakePlant(p->problem);
  return p;
}

// A start state: finite (ToVector) and within the divergence bound.
Eigen::VectorXd StartState(const PyPlant& p, py::handle value, const char* what) {
  const Eigen::VectorXd x = ToVector(value, p.plant->state_dim(), what);
  if (x.norm() > p.bound())
    throw ConfigError(std::string(what) + " has norm " + std::to_string(x.norm()) + ", beyond the divergence bound " +
                      std::to_string(p.bound()));
  return x;
}

void Reset(PyPlant& p, const Eigen::VectorXd& x) {
  py::gil_scoped_release release;
  p.plant->Reset(x);
  p.started = true;
}

void CheckStarted(const PyPlant& p, const char* who) {
  if (!p.started)
    throw std::runtime_error(std::string(who) +
                             ": the plant has no episode (call reset() first; after a non-finite state, reset() again)");
}

const Eigen::VectorXd& StepPlant(PyPlant& p, const Eigen::VectorXd& v, bool actuators) {
  {
    py::gil_scoped_release release;
    if (actuators)
      p.plant->StepActuators(v);
    else
      p.plant->Step(v);
  }
  return p.plant->state();
}

// Plant.step / step_actuators: one period from a started episode; a state that stops being finite
// ends the episode (reset() again) and raises.
py::array_t<double> StepChecked(PyPlant& p, py::handle input, bool actuators) {
  const char* who = actuators ? "Plant.step_actuators()" : "Plant.step()";
  CheckStarted(p, who);
  const Eigen::VectorXd v =
      ToVector(input, actuators ? p.plant->actuator_dim() : p.plant->input_dim(), actuators ? "F" : "u");
  const Eigen::VectorXd& s = StepPlant(p, v, actuators);
  if (!s.allFinite()) {
    p.started = false;
    throw py::value_error(std::string(who) + ": the state is no longer finite (diverged); reset() to start again");
  }
  return ToArray(s);
}

py::tuple PlantState(const PyPlant& p) {
  return py::make_tuple(1, SettingsToJson(p.problem.settings).dump(), p.lesion, p.plant->SaveState(), p.started);
}

std::unique_ptr<PyPlant> PlantFromState(const py::tuple& t) {
  if (t.size() != 5 || t[0].cast<int>() != 1) throw py::value_error("not a pickled epinet.Plant");
  auto p = MakePlant(ResolveSettingsJson(json::parse(t[1].cast<std::string>())));
  p->lesion = t[2].cast<std::vector<int>>();
  p->plant->SetLesion(p->lesion);
  p->plant->RestoreState(t[3].cast<std::vector<double>>());
  p->started = t[4].cast<bool>();
  return p;
}

// ---- Box ------------------------------------------------------------------------------------------

// A float64 box [low, high] of shape (d,): what Gymnasium's spaces.Box describes.
struct Box {
  Eigen::VectorXd low, high;
};

py::object MakeSpace(const Eigen::VectorXd& low, const Eigen::VectorXd& high) {
  try {
    py::module_ spaces = py::module_::import("gymnasium.spaces");
    return spaces.attr("Box")("low"_a = low, "high"_a = high, "dtype"_a = py::module_::import("numpy").attr("float64"));
  } catch (const py::error_already_set& e) {
    if (!e.matches(PyExc_ImportError)) throw;
  }
  return py::cast(Box{low, high});
}

std::string BoxRepr(const Box& b) {
  auto bound = [](const Eigen::VectorXd& v) {
    if (v.size() && (v.array() == v(0)).all()) {
      std::ostringstream o;
      o << v(0);
      return o.str();
    }
    return py::repr(py::cast(v)).cast<std::string>();
  };
  return "Box(" + bound(b.low) + ", " + bound(b.high) + ", (" + std::to_string(b.low.size()) + ",), float64)";
}

// ---- Env ------------------------------------------------------------------------------------------

struct PyEnv {
  std::unique_ptr<PyPlant> p;
  bool actuator_mode = false;
  int max_steps = 0;
  std::function<bool(const Eigen::VectorXd&)> fell;
  Rng rng;
  int t = 0;
  bool ended = false;
  std::string render_mode;  // "rgb_array" or "" (render() returns None)
#ifdef EPINET_WITH_RENDER
  render::RenderSettings rs;
  std::unique_ptr<render::EpisodeRenderer> renderer;
#endif
  py::object obs_space, act_space;

  int obs_dim() const { return actuator_mode ? 2 * p->problem.m : p->plant->state_dim(); }
  int act_dim() const { return actuator_mode ? p->plant->actuator_dim() : p->plant->input_dim(); }
  Eigen::VectorXd Obs() const {
    const Eigen::VectorXd& s = p->plant->state();
    return actuator_mode ? Eigen::VectorXd(s.head(2 * p->problem.m)) : s;
  }
};

struct EnvOptions {
  std::string action = "network";
  std::optional<long long> max_steps;
  std::string render_mode = "rgb_array";
  int width = 320, height = 240;
  std::string camera = "auto";
  bool overlays = true;
};

void MakeSpaces(PyEnv& e) {
  const double inf = std::numeric_limits<double>::infinity();
  e.obs_space = MakeSpace(Eigen::VectorXd::Constant(e.obs_dim(), -inf), Eigen::VectorXd::Constant(e.obs_dim(), inf));
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(e.act_dim(), -inf), hi = -lo;
  if (e.actuator_mode) {
    if (auto* mp = dynamic_cast<const MujocoPlant*>(e.p->plant.get())) {
      const mjModel* m = mp->model();
      for (int j = 0; j < mp->mapping().a(); ++j) {
        const int id = mp->mapping().actuators[j];
        if (m->actuator_ctrllimited[id]) {
          lo(j) = m->actuator_ctrlrange[2 * id];
          hi(j) = m->actuator_ctrlrange[2 * id + 1];
        }
      }
    }
  }
  e.act_space = MakeSpace(lo, hi);
}

std::unique_ptr<PyEnv> MakeEnv(std::unique_ptr<PyPlant> plant, const EnvOptions& o) {
  auto e = std::make_unique<PyEnv>();
  e->p = std::move(plant);
  if (o.action != "network" && o.action != "actuator")
    throw ConfigError("make_env(): action must be \"network\" (the paper's u) or \"actuator\" (raw controls), got \"" +
                      o.action + "\"");
  e->actuator_mode = o.action == "actuator";
  e->max_steps = static_cast<int>(o.max_steps.value_or(e->p->problem.settings.T));
  e->fell = e->p->backend->FellPredicate(e->p->problem);
  e->rng.seed(e->p->problem.settings.seed);
  if (o.render_mode != "rgb_array" && !o.render_mode.empty())
    throw ConfigError("make_env(): render_mode must be \"rgb_array\" or None, got \"" + o.render_mode + "\"");
  e->render_mode = o.render_mode;
#ifdef EPINET_WITH_RENDER
  e->rs.width = o.width;
  e->rs.height = o.height;
  e->rs.camera = o.camera;
  e->rs.overlays = o.overlays;
#endif
  MakeSpaces(*e);
  return e;
}

py::dict StepInfo(const PyEnv& e) {
  py::dict info;
  info["t"] = e.t;
  info["time"] = e.t * e.p->problem.settings.dt;
  return info;
}

py::tuple EnvReset(PyEnv& e, py::object seed, py::object options) {
  if (!seed.is_none()) {
    if (PyBool_Check(seed.ptr()) || !PyIndex_Check(seed.ptr()))
      throw py::type_error("Env.reset(): seed must be an integer, got " + py::repr(seed).cast<std::string>());
    const long long s = py::reinterpret_steal<py::int_>(PyNumber_Index(seed.ptr())).cast<long long>();
    if (s < 0) throw ConfigError("Env.reset(): seed must be non-negative, got " + std::to_string(s));
    e.rng.seed(static_cast<std::uint64_t>(s));
  }
  const Problem& pr = e.p->problem;
  Eigen::VectorXd x0;
  if (!options.is_none()) {
    if (!py::isinstance<py::dict>(options))
      throw py::type_error("Env.reset(): options must be a dict or None, got " + py::repr(options).cast<std::string>());
    py::dict opts = options.cast<py::dict>();
    for (auto item : opts) {
      const std::string key = py::str(item.first);
      if (key != "state" && key != "theta0")
        throw py::type_error("Env.reset(): unknown option '" + key + "'; accepted: state, theta0");
    }
    if (opts.contains("state") && opts.contains("theta0"))
      throw py::type_error("Env.reset(): give options 'state' or 'theta0', not both");
    if (opts.contains("state")) {
      if (e.actuator_mode) {
        x0 = Eigen::VectorXd::Zero(e.p->plant->state_dim());
        x0.head(2 * pr.m) = ToVector(opts["state"], 2 * pr.m, "Env.reset(): options['state']");
      } else {
        x0 = ToVector(opts["state"], e.p->plant->state_dim(), "Env.reset(): options['state']");
      }
    } else if (opts.contains("theta0")) {
      py::object a = opts["theta0"];
      if (PyBool_Check(a.ptr()) || !PyNumber_Check(a.ptr()))
        throw py::type_error("Env.reset(): options['theta0'] must be a number (degrees)");
      const double deg = a.cast<double>();
      if (!std::isfinite(deg)) throw ConfigError("Env.reset(): options['theta0'] must be finite");
      x0 = TaskInitialState(pr, deg);
    }
  }
  if (x0.size() == 0) x0 = pr.D.Sample(e.rng);
  if (e.actuator_mode) x0.tail(pr.n).setZero();
  if (!x0.allFinite() || x0.norm() > e.p->bound())
    throw ConfigError("Env.reset(): the start state has norm " + std::to_string(x0.norm()) +
                      ", beyond the divergence bound " + std::to_string(e.p->bound()));
  Reset(*e.p, x0);
  e.t = 0;
  e.ended = false;
  return py::make_tuple(ToArray(e.Obs()), StepInfo(e));
}

py::tuple EnvStep(PyEnv& e, py::handle action) {
  if (!e.p->started) throw std::runtime_error("Env.step() before reset(): call reset() first");
  if (e.ended) throw std::runtime_error("Env.step(): the episode has ended (terminated or truncated): call reset()");
  const Eigen::VectorXd a = ToVector(action, e.act_dim(), "action");
  const CostWeights& w = e.p->problem.cost;
  const Eigen::VectorXd& omega = e.p->plant->state();
  double c = omega.dot(w.Q * omega);
  if (!e.actuator_mode) c += a.dot(w.R * a);
  const Eigen::VectorXd& next = StepPlant(*e.p, a, e.actuator_mode);
  ++e.t;
  const StateCheck check = CheckState(next, e.p->bound(), e.fell);
  const bool terminated = check.cut != StateCut::kNone;
  const bool truncated = !terminated && e.t >= e.max_steps;
  e.ended = terminated || truncated;
  py::dict info = StepInfo(e);
  info["cost"] = c;
  if (terminated) info["cut"] = check.cut == StateCut::kFell ? "fell" : "diverged";
  return py::make_tuple(ToArray(e.Obs()), -c, terminated, truncated, info);
}

py::object EnvRender(PyEnv& e) {
  if (e.render_mode.empty()) return py::none();
#ifdef EPINET_WITH_RENDER
  auto* mp = dynamic_cast<const MujocoPlant*>(e.p->plant.get());
  auto* mb = dynamic_cast<const MujocoBackend*>(e.p->backend.get());
  if (!mp || !mb) throw ConfigError("Env.render() needs the MuJoCo backend (make_env(..., backend=\"mujoco\"))");
  render::Image image;
  {
    py::gil_scoped_release release;
    if (!e.renderer)
      e.renderer = std::make_unique<render::EpisodeRenderer>(mp->model(), e.p->problem.plant().View(e.p->problem, mb->info()), e.rs);
    RecordedEpisode ep;
    ep.title = "epinet.Env";
    ep.lesion = e.p->lesion;
    RecordedFrame f;
    f.time = mp->data()->time;
    f.qpos = Eigen::Map<const Eigen::VectorXd>(mp->data()->qpos, mp->model()->nq);
    f.x = mp->x();
    ep.frames.push_back(std::move(f));
    image = e.renderer->RenderFrame(ep, 0, render::EpisodeXScale(ep));
  }
  py::array_t<std::uint8_t> out({static_cast<py::ssize_t>(image.height), static_cast<py::ssize_t>(image.width), py::ssize_t{3}});
  std::copy(image.rgb.begin(), image.rgb.end(), out.mutable_data());
  return out;
#else
  throw ConfigError("Env.render(): this epinet was built without rendering (EPINET_RENDER off)");
#endif
}

py::tuple EnvState(const PyEnv& e) {
  std::ostringstream rng;
  rng << e.rng;
  int width = 0, height = 0;
  std::string camera;
  bool overlays = true;
#ifdef EPINET_WITH_RENDER
  width = e.rs.width, height = e.rs.height, camera = e.rs.camera, overlays = e.rs.overlays;
#endif
  return py::make_tuple(1, PlantState(*e.p), e.actuator_mode ? "actuator" : "network", e.max_steps, e.render_mode,
                        width, height, camera, overlays, e.t, e.ended, rng.str());
}

std::unique_ptr<PyEnv> EnvFromState(const py::tuple& t) {
  if (t.size() != 12 || t[0].cast<int>() != 1) throw py::value_error("not a pickled epinet.Env");
  EnvOptions o;
  o.action = t[2].cast<std::string>();
  o.max_steps = t[3].cast<long long>();
  o.render_mode = t[4].cast<std::string>();
  o.width = t[5].cast<int>();
  o.height = t[6].cast<int>();
  o.camera = t[7].cast<std::string>();
  o.overlays = t[8].cast<bool>();
  auto e = MakeEnv(PlantFromState(t[1].cast<py::tuple>()), o);
  e->t = t[9].cast<int>();
  e->ended = t[10].cast<bool>();
  std::istringstream rng(t[11].cast<std::string>());
  rng >> e->rng;
  return e;
}

std::vector<std::string> EnvNames() {
  std::vector<std::string> v = RunArgNames();
  for (const char* n : {"action", "max_episode_steps", "render_mode", "width", "height", "camera", "overlays"}) v.push_back(n);
  return v;
}

std::unique_ptr<PyEnv> MakeEnvFromArgs(const py::args& args, const py::kwargs& kwargs) {
  const Args a("make_env", args, kwargs, EnvNames(), {}, true);
  EnvOptions o;
  o.action = a.Str("action").value_or(o.action);
  o.max_steps = a.Int("max_episode_steps", 1, 100000000);
  if (a.Given("render_mode") && a.Get("render_mode").is_none())
    o.render_mode.clear();
  else
    o.render_mode = a.Str("render_mode").value_or(o.render_mode);
  o.width = static_cast<int>(a.Int("width", 1, 8192).value_or(o.width));
  o.height = static_cast<int>(a.Int("height", 1, 8192).value_or(o.height));
  o.camera = a.Str("camera").value_or(o.camera);
  o.overlays = a.Bool("overlays").value_or(o.overlays);
  auto e = MakeEnv(MakePlant(ResolveArgs(RunArgsOf(a))), o);
  EmitWarnings();
  return e;
}

const char* kEnvDoc = R"doc(make_env(plant=None, backend=None, config=None, seed=None, model=None, joints=None, actuators=None, action="network", max_episode_steps=None, render_mode="rgb_array", width=320, height=240, camera="auto", overlays=True, **keys) -> Env

The plant of `learn` with the same arguments (same b, backend, cost Q, R and initial-state
distribution D) behind the Gymnasium API (reset / step / render / close), for the presets and any
MJCF model (model="file.xml" or a shipped model by name).

action     "network": obs = Omega = [Psi; nu; x] (n',), action = u (n,), the paper's network
           input; reward = -(Omega'Q Omega + u'R u), the learner's per-step cost
           "actuator": obs = [Psi; nu] (2m,), action = the actuator inputs F (MuJoCo: ctrl of the
           mapped actuators, clamped to ctrlrange where limited), x held at 0; reward = -Omega'Q Omega
max_episode_steps   truncation after this many steps (default: the run's T)
render_mode "rgb_array" (render() returns an (height, width, 3) uint8 array; MuJoCo backend) or None
camera, overlays    as render_frames
terminated = the learner's cut (state not finite or beyond the divergence bound, or the plant's
fall rule, info["cut"] says which); truncated = max_episode_steps reached. Non-finite actions raise
ValueError. Picklable with its state (copy.deepcopy gives an env that continues bit for bit).)doc";

}  // namespace

void RegisterEnv(py::module_& m) {
  py::class_<Box>(m, "Box",
                  "A float64 box [low, high] of shape (d,), as gymnasium.spaces.Box (which make_env returns\n"
                  "instead when gymnasium is importable).")
      .def_property_readonly("shape", [](const Box& b) { return py::make_tuple(b.low.size()); })
      .def_property_readonly("dtype", [](const Box&) { return py::module_::import("numpy").attr("dtype")("float64"); })
      .def_property_readonly("low", [](const Box& b) { return ToArray(b.low); }, "lower bounds, ndarray (d,)")
      .def_property_readonly("high", [](const Box& b) { return ToArray(b.high); }, "upper bounds, ndarray (d,)")
      .def(
          "contains",
          [](const Box& b, py::handle x) {
            py::array_t<double> a = py::module_::import("numpy").attr("asarray")(x, "dtype"_a = "float64");
            if (a.ndim() != 1 || a.shape(0) != b.low.size()) return false;
            for (Eigen::Index i = 0; i < b.low.size(); ++i)
              if (!(a.at(i) >= b.low(i) && a.at(i) <= b.high(i))) return false;
            return true;
          },
          "x"_a, "x has the box's shape and lies within its bounds")
      .def("__contains__", [](const Box& b, py::handle x) {
        return py::cast(b).attr("contains")(x).cast<bool>();
      })
      .def(
          "sample",
          [](const Box& b, py::object seed) {
            // As Gymnasium: uniform on bounded coordinates, normal on unbounded ones.
            py::object rng = py::module_::import("numpy").attr("random").attr("default_rng")(seed);
            Eigen::VectorXd out(b.low.size());
            for (Eigen::Index i = 0; i < out.size(); ++i) {
              const bool lo = std::isfinite(b.low(i)), hi = std::isfinite(b.high(i));
              if (lo && hi) out(i) = rng.attr("uniform")(b.low(i), b.high(i)).cast<double>();
              else if (lo) out(i) = b.low(i) + rng.attr("exponential")().cast<double>();
              else if (hi) out(i) = b.high(i) - rng.attr("exponential")().cast<double>();
              else out(i) = rng.attr("normal")().cast<double>();
            }
            return ToArray(out);
          },
          "seed"_a = py::none(), "a random point of the box, ndarray (d,)")
      .def("__repr__", &BoxRepr)
      .def(py::pickle([](const Box& b) { return py::make_tuple(b.low, b.high); },
                      [](const py::tuple& t) { return Box{t[0].cast<Eigen::VectorXd>(), t[1].cast<Eigen::VectorXd>()}; }));

  py::class_<PyPlant>(m, "Plant",
                      "The plant a learner run drives (Omega = [Psi; nu; x], u the network input), with\n"
                      "the readout b of its seed: the same maths as the learner's episodes. Picklable with\n"
                      "its state.")
      .def_property_readonly("state_dim", [](const PyPlant& p) { return p.plant->state_dim(); }, "n' = 2m + n")
      .def_property_readonly("input_dim", [](const PyPlant& p) { return p.plant->input_dim(); }, "n")
      .def_property_readonly("actuator_dim", [](const PyPlant& p) { return p.plant->actuator_dim(); },
                             "a, the actuator inputs F = b x")
      .def_property_readonly("dt", [](const PyPlant& p) { return p.problem.settings.dt; }, "control period (s)")
      .def_property_readonly("state_names", [](const PyPlant& p) { return StateNames(p.problem); },
                             "names of Omega's entries: the plant coordinates, their velocities, x0 ... x{n-1}")
      .def_property_readonly("actuator_names", [](const PyPlant& p) { return ActuatorNames(p.problem); })
      .def(
          "reset",
          [](PyPlant& p, py::object omega0) {
            const Eigen::VectorXd x =
                omega0.is_none() ? TaskInitialState(p.problem) : StartState(p, omega0, "Plant.reset(): omega0");
            Reset(p, x);
            return ToArray(p.plant->state());
          },
          "omega0"_a = py::none(),
          "Start an episode from Omega0 (ndarray (n',), finite, within the divergence bound; default:\n"
          "the task check's start state); returns the state, ndarray (n',).")
      .def(
          "step",
          [](PyPlant& p, py::handle u) { return StepChecked(p, u, false); },
          "u"_a,
          "Advance one control period with network input u (ndarray (n,), finite); returns Omega_{t+1},\n"
          "ndarray (n',). Raises ValueError before reset() and when the state stops being finite.")
      .def(
          "step_actuators",
          [](PyPlant& p, py::handle F) { return StepChecked(p, F, true); },
          "F"_a,
          "Advance one control period with the actuator inputs F (ndarray (a,)) in place of b x; x is\n"
          "unchanged. Returns Omega_{t+1}.")
      .def_property_readonly("state", [](const PyPlant& p) { return ToArray(p.plant->state()); },
                             "Omega, ndarray (n',)")
      .def(
          "set_lesion",
          [](PyPlant& p, py::handle units) {
            std::vector<int> u = ToIndexList(units, "units");
            p.plant->SetLesion(u);
            p.lesion = std::move(u);
          },
          "units"_a, "Zero these columns of the readout b (paper Sec. III-C); [] restores the intact network.")
      .def_property_readonly("lesion", [](const PyPlant& p) { return p.lesion; }, "the lesioned units")
      .def(
          "task_initial_state",
          [](const PyPlant& p, double theta0_deg) {
            if (!std::isfinite(theta0_deg)) throw ConfigError("task_initial_state(): theta0_deg must be finite");
            return ToArray(TaskInitialState(p.problem, theta0_deg));
          },
          "theta0_deg"_a = 5.0, "The task check's start state (cart-pole: theta0 in degrees, the rest 0), (n',).")
      .def_property_readonly("problem", [](const PyPlant& p) { return ProblemDict(p.problem); },
                             "the problem of the run (A, B, Q, R, W0, b, ...), as LearnResult.problem")
      .def("__repr__",
           [](const PyPlant& p) {
             return "<epinet.Plant " + p.Name() + " n=" + std::to_string(p.problem.n) + " state_dim=" +
                    std::to_string(p.plant->state_dim()) + " input_dim=" + std::to_string(p.plant->input_dim()) +
                    (p.started ? "" : " (not reset)") + ">";
           })
      .def(py::pickle(&PlantState, &PlantFromState));

  m.def(
      "make_plant",
      [](py::args args, py::kwargs kwargs) {
        const Args a("make_plant", args, kwargs, RunArgNames(), {}, true);
        auto p = MakePlant(ResolveArgs(RunArgsOf(a)));
        EmitWarnings();
        return p;
      },
      R"doc(make_plant(plant=None, backend=None, config=None, seed=None, model=None, joints=None, actuators=None, **keys) -> Plant

The Plant that `learn` with the same arguments would drive (same b, same backend).
Arguments as for learn. Raises epinet.ConfigError.)doc");

  py::class_<PyEnv>(m, "Env", "A Gymnasium-style environment of an epinet plant (see make_env).")
      .def(py::init(&MakeEnvFromArgs), kEnvDoc)
      .def("reset", &EnvReset, py::kw_only(), "seed"_a = py::none(), "options"_a = py::none(),
           "reset(*, seed=None, options=None) -> (obs, info)\n\n"
           "Start an episode. seed reseeds the env's generator; options: {'state': Omega0 (or [Psi; nu] in\n"
           "actuator mode)} or {'theta0': degrees} (the task start); else Omega0 is drawn from D.")
      .def("step", &EnvStep, "action"_a,
           "step(action) -> (obs, reward, terminated, truncated, info)\n\n"
           "One control period. info: t, time (s), cost (= -reward) and, when terminated, cut ('fell' or\n"
           "'diverged'). Raises ValueError for a non-finite action or a step outside an episode.")
      .def("render", &EnvRender, "The current frame, ndarray (height, width, 3) uint8 (None without render_mode).")
      .def("close", [](PyEnv& e) {
#ifdef EPINET_WITH_RENDER
        e.renderer.reset();
#else
        (void)e;
#endif
      }, "Release the renderer.")
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](PyEnv& e, py::args) {
#ifdef EPINET_WITH_RENDER
        e.renderer.reset();
#else
        (void)e;
#endif
        return false;
      })
      .def_property_readonly("observation_space", [](const PyEnv& e) { return e.obs_space; })
      .def_property_readonly("action_space", [](const PyEnv& e) { return e.act_space; })
      .def_property_readonly("action_mode", [](const PyEnv& e) { return e.actuator_mode ? "actuator" : "network"; })
      .def_property_readonly("dt", [](const PyEnv& e) { return e.p->problem.settings.dt; }, "control period (s)")
      .def_property_readonly("t", [](const PyEnv& e) { return e.t; }, "steps since reset()")
      .def_property_readonly("time", [](const PyEnv& e) { return e.t * e.p->problem.settings.dt; }, "t * dt (s)")
      .def_property_readonly("max_episode_steps", [](const PyEnv& e) { return e.max_steps; })
      .def_property_readonly("state_names", [](const PyEnv& e) {
        std::vector<std::string> names = StateNames(e.p->problem);
        names.resize(e.obs_dim());
        return names;
      }, "names of the observation's entries")
      .def_property_readonly("actuator_names", [](const PyEnv& e) { return ActuatorNames(e.p->problem); })
      .def_property_readonly("Q", [](const PyEnv& e) { return Eigen::MatrixXd(e.p->problem.cost.Q); }, "state cost weight (n', n')")
      .def_property_readonly("R", [](const PyEnv& e) { return Eigen::MatrixXd(e.p->problem.cost.R); }, "input cost weight (n, n)")
      .def_property_readonly("plant", [](PyEnv& e) { return e.p.get(); }, py::return_value_policy::reference_internal,
                             "the Plant the env steps (its state is the env's)")
      .def_property_readonly("unwrapped", [](py::object self) { return self; })
      .def_property_readonly("problem", [](const PyEnv& e) { return ProblemDict(e.p->problem); })
      .def_property_readonly("render_mode", [](const PyEnv& e) -> py::object {
        return e.render_mode.empty() ? py::object(py::none()) : py::object(py::str(e.render_mode));
      })
      .def_property_readonly("metadata", [](const PyEnv& e) {
        py::dict d;
        d["render_modes"] = py::make_tuple("rgb_array");
        d["render_fps"] = 1.0 / e.p->problem.settings.dt;
        return d;
      })
      .def("__repr__", [](const PyEnv& e) {
        return "<epinet.Env " + e.p->Name() + " action=" + (e.actuator_mode ? "actuator" : "network") + " obs=(" +
               std::to_string(e.obs_dim()) + ",) act=(" + std::to_string(e.act_dim()) + ",) dt=" +
               Format("%g", e.p->problem.settings.dt) + " t=" + std::to_string(e.t) + ">";
      })
      .def(py::pickle(&EnvState, &EnvFromState));

  m.def("make_env", [](py::args args, py::kwargs kwargs) { return MakeEnvFromArgs(args, kwargs); }, kEnvDoc);
}

}  // namespace epinet::python
