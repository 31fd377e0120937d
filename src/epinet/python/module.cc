// The Python module `epinet`: a thin layer over the jobs the command line runs.
//
//   learn          Config (dict or JSON file, keyword arguments on top, as the CLI's flags on top
//                  of --config) → Resolve → Settings → MakeBackend → RunLearn (jobs/learn_job.h)
//   LearnResult    the LearnReport in memory; save() is WriteLearnOutputs, the writer of
//                  `epinet learn --out`
//   linearize      RunLinearize + LinearizeReportJson (jobs/linearize_job.h)
//   make_plant     the Plant a learner run drives: BuildProblem, the backend's Prepare and MakePlant
//   render_frames  RunRenderJob (jobs/render_job.h) with PNG frames in a temporary directory,
//                  read back as one (N, H, W, 3) uint8 array
//
// Every C++ computation runs with the GIL released. ConfigError (core/error.h) becomes
// epinet.ConfigError, a ValueError subclass with the command line's one-line message.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "epinet/backends/factory.h"
#include "epinet/core/error.h"
#include "epinet/core/io.h"
#include "epinet/core/version.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/jobs/linearize_job.h"
#include "epinet/mujoco/model.h"
#include "epinet/python/convert.h"
#include "epinet/core/output_set.h"
#include "epinet/plants/problem.h"
#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"
#ifdef EPINET_WITH_RENDER
#include "epinet/jobs/render_job.h"
#include "epinet/render/png_io.h"
#endif

namespace epinet::python {
namespace {

namespace fs = std::filesystem;
using namespace pybind11::literals;

// os.fspath(value) as a C++ string.
std::string FsPath(py::handle value) {
  return py::str(py::module_::import("os").attr("fspath")(value)).cast<std::string>();
}

// ---- settings: the command line's path ----------------------------------------------------------

// The keyword arguments of learn / make_plant, applied on top of the config as `epinet learn`
// applies its flags on top of --config. They go through ConfigFromJson as config keys, so they
// are checked (and named in errors) exactly as the same keys of a JSON config.
struct RunArgs {
  py::object plant, backend, config, seed, model, joints, actuators;
  py::dict keys;  // further config keys given as keyword arguments (n=10, T=400, …)
};

Settings ResolveArgs(const RunArgs& a) {
  // Conversion needs the GIL; parsing and resolving do not, but are quick.
  Config c;
  if (!a.config.is_none()) {
    if (PyUnicode_Check(a.config.ptr()) || py::isinstance(a.config, py::module_::import("os").attr("PathLike"))) {
      const std::string path = FsPath(a.config);
      c = ConfigFromFile(path, c);
    } else if (py::isinstance<py::dict>(a.config)) {
      c = ConfigFromJson(ToJson(a.config, "config"), c);
    } else {
      throw py::type_error("config must be a dict of config keys or the path of a JSON config file");
    }
  }
  nlohmann::json flags = nlohmann::json::object();
  auto put = [&](const char* key, const py::object& v) {
    if (!v.is_none()) flags[key] = ToJson(v, key);
  };
  put("plant", a.plant);
  put("backend", a.backend);
  put("seed", a.seed);
  put("model", a.model);
  put("joints", a.joints);
  put("actuators", a.actuators);
  for (auto item : a.keys) {
    const std::string key = py::str(item.first);
    flags[key] = ToJson(item.second, key);
  }
  if (!flags.empty()) c = ConfigFromJson(flags, c);
  // The rules `epinet learn` applies to its merged config (setup/settings.h); model= without
  // plant= is the generic MJCF plant, as --model without --plant.
  ApplyModelRules(c, a.plant.is_none() && !a.model.is_none());
  return Resolve(c);  // a plant that takes any model resolves its defaults from it
}

// problem.json's content (matrices as NumPy arrays), plus `backend_info` (problem.json's "mujoco",
// None for the linear backend) and the reference system even when it is the paper's.
py::dict ProblemDict(const Problem& pr) {
  py::dict d = FromJson(ProblemJson(pr), true);
  if (d.contains("mujoco")) PyDict_DelItemString(d.ptr(), "mujoco");
  const AugmentedSystem ref = pr.ReferenceSystem();
  d["A_reference"] = ref.A;
  d["B_reference"] = ref.B;
  d["Omega0_mean"] = Eigen::VectorXd(pr.D.mean);
  d["Omega0_half_width"] = Eigen::VectorXd(pr.D.half_width);
  d["backend_info"] = FromJson(pr.backend_info);
  return d;
}

// ---- learn ----------------------------------------------------------------------------------------

struct PyLearnResult {
  std::shared_ptr<const LearnReport> rep;

  const LearnReport& r() const { return *rep; }

  py::dict Iterations() const {
    const auto& h = r().learn.history;
    const auto& m = r().metrics;
    const size_t N = h.size();
    py::array_t<long long> k(N), samples(N), rank(N);
    py::array_t<bool> lesioned(N);
    py::array_t<double> gamma(N), W_rel_err(N), dH_rel(N), H_eval_err(N), J_ratio(N), cost(N), cond(N), secs(N);
    for (size_t i = 0; i < N; ++i) {
      k.mutable_at(i) = h[i].k;
      gamma.mutable_at(i) = h[i].gamma;
      samples.mutable_at(i) = h[i].samples;
      W_rel_err.mutable_at(i) = m[i].W_rel_err;
      dH_rel.mutable_at(i) = h[i].dH_rel;
      H_eval_err.mutable_at(i) = m[i].H_eval_err;
      J_ratio.mutable_at(i) = m[i].J_ratio;
      cost.mutable_at(i) = h[i].episode_cost;
      lesioned.mutable_at(i) = h[i].lesioned;
      rank.mutable_at(i) = h[i].rank;
      cond.mutable_at(i) = h[i].cond_estimate;
      secs.mutable_at(i) = h[i].seconds;
    }
    // The columns of iterations.csv, in its order.
    py::dict d;
    d["k"] = k;
    d["gamma"] = gamma;
    d["samples"] = samples;
    d["W_rel_err"] = W_rel_err;
    d["dH_rel"] = dH_rel;
    d["H_eval_err"] = H_eval_err;
    d["J_ratio"] = J_ratio;
    d["episode_cost"] = cost;
    d["lesioned"] = lesioned;
    d["rank"] = rank;
    d["cond_estimate"] = cond;
    d["seconds"] = secs;
    py::list solver;  // the solver each iteration's regression used (auto: csne or its qr fallback)
    for (size_t i = 0; i < N; ++i) solver.append(ToString(h[i].solver_used));
    d["solver"] = py::module_::import("numpy").attr("array")(solver);
    if (r().problem.plant().reports_limits()) {  // limit activity per iteration
      const auto& lim = r().limits_per_iteration;
      py::array_t<long long> clamped(N), joint_limit(N);
      for (size_t i = 0; i < N; ++i) {
        clamped.mutable_at(i) = i < lim.size() ? lim[i].ctrl_clamped : 0;
        joint_limit.mutable_at(i) = i < lim.size() ? lim[i].joint_limit : 0;
      }
      d["ctrl_clamped"] = clamped;
      d["joint_limit"] = joint_limit;
    }
    return d;
  }

  py::dict Task() const {
    const TaskOutcome& t = r().task;
    py::dict d;
    d["success"] = t.success;
    d["final_error"] = t.final_error;
    d["max_abs_theta_deg"] = t.max_abs_theta_deg;
    d["cost"] = t.cost;
    d["diverged"] = t.diverged;
    // Ω_0 … Ω_T of the noise-free task episode on the learner's plant, one row per step.
    Eigen::MatrixXd traj(t.trajectory.size(), t.trajectory.empty() ? 0 : t.trajectory[0].size());
    for (size_t i = 0; i < t.trajectory.size(); ++i) traj.row(i) = t.trajectory[i].transpose();
    d["trajectory"] = traj;
    return d;
  }

  // result.json's content (matrices as NumPy arrays; its episode count as `iterations_run`), with
  // the W* of the intact plant and the lesion fields always present, the task's generic fields and
  // trajectory merged into `task`, and the resolved config, the problem and the per-iteration
  // columns.
  py::dict ToDict() const {
    const LearnReport& p = r();
    py::dict d = FromJson(LearnResultJson(p), true);
    d["iterations_run"] = d["iterations"];
    d["W_star_intact"] = p.W_star_intact;
    d["lesion_units"] = p.final_lesion;
    d["lesion_episode"] = p.learn.lesion_episode;
    py::dict task = Task();
    for (auto item : py::dict(d["task"])) task[item.first] = item.second;
    d["task"] = task;
    d["config"] = FromJson(SettingsToJson(p.problem.settings), true);
    d["problem"] = ProblemDict(p.problem);
    d["iterations"] = Iterations();
    return d;
  }
};

PyLearnResult Learn(const RunArgs& args) {
  const Settings s = ResolveArgs(args);
  auto rep = std::make_shared<LearnReport>();
  {
    py::gil_scoped_release release;
    const std::unique_ptr<PlantBackend> backend = MakeBackend(s);  // loads and checks a MuJoCo model
    *rep = RunLearn(s, *backend);
  }
  return PyLearnResult{std::move(rep)};
}

void Save(const PyLearnResult& res, const py::object& dir) {
  const std::string d = FsPath(dir);
  py::gil_scoped_release release;
  // The command line's rules (core/output_set.h): a learn output set is replaced whole, any other
  // non-empty directory is refused.
  OutputSet set(d, "dir", ReplacingSet("result.json"));
  WriteLearnOutputs(set.staging(), res.r());
  set.Commit();
}

// ---- the plant ------------------------------------------------------------------------------------

// The Plant of a learner run with its problem and backend (which must outlive it).
struct PyPlant {
  std::unique_ptr<PlantBackend> backend;
  Problem problem;
  std::unique_ptr<Plant> plant;
};

std::unique_ptr<PyPlant> MakePlant(const RunArgs& args) {
  const Settings s = ResolveArgs(args);
  auto p = std::make_unique<PyPlant>();
  py::gil_scoped_release release;
  p->backend = MakeBackend(s);
  Rng rng(s.seed);  // as RunLearn: b from the run's seed, then the backend completes the problem
  p->problem = BuildProblem(s, rng);
  p->backend->Prepare(p->problem);
  p->plant = p->backend->MakePlant(p->problem);
  return p;
}

// ---- linearize ------------------------------------------------------------------------------------

py::object LinearizeModel(py::object model, double dt, const std::string& plant, py::object joints, py::object actuators,
                   double eps) {
  std::vector<std::string> j, a;
  if (!joints.is_none()) j = joints.cast<std::vector<std::string>>();
  if (!actuators.is_none()) a = actuators.cast<std::vector<std::string>>();
  std::string path = model.is_none() ? std::string() : FsPath(model);
  nlohmann::json out;
  {
    py::gil_scoped_release release;
    if (path.empty()) path = FindPlant(plant).DefaultModelPath();
    if (path.empty()) throw ConfigError("linearize(plant=\"" + plant + "\") needs model=");
    out = LinearizeReportJson(RunLinearize(path, j, a, dt, eps));
  }
  return FromJson(out, true);
}

// ---- render_frames --------------------------------------------------------------------------------

#ifdef EPINET_WITH_RENDER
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

py::array_t<std::uint8_t> RenderFrames(py::object plant, py::object policy, int width, int height, double seconds,
                                       double fps, double theta0_deg, py::object lesion, const std::string& camera,
                                       py::object model, py::object config, py::object seed) {
  render::RenderJobSettings job;
  TempDir tmp;
  std::shared_ptr<const LearnReport> rep;
  if (py::isinstance<PyLearnResult>(policy)) {
    rep = policy.cast<const PyLearnResult&>().rep;
    job.plant = rep->problem.settings.plant;
  } else if (!policy.is_none()) {
    fs::path p = FsPath(policy);
    if (fs::is_directory(p)) p /= "result.json";
    job.policy = p.string();
  }
  if (!plant.is_none()) job.plant = plant.cast<std::string>();
  if (!model.is_none()) job.model = FsPath(model);
  if (!config.is_none()) {
    // As `epinet render --config`: a JSON file; a dict is written to one.
    if (py::isinstance<py::dict>(config)) {
      job.config = (tmp.path / "config.json").string();
      WriteFileAtomic(job.config, ToJson(config, "config").dump(2) + "\n");
    } else {
      job.config = FsPath(config);
    }
  }
  if (!seed.is_none()) {
    const long long s = seed.cast<long long>();
    if (s < 0) throw ConfigError("seed must be non-negative");
    job.seed = static_cast<std::uint64_t>(s);
  }
  job.lesion = ToIndexList(lesion, "lesion");
  job.theta0_deg = theta0_deg;
  job.duration_s = seconds;
  job.render.width = width;
  job.render.height = height;
  job.render.camera = camera;
  job.out.fps = fps;
  job.out.frames_dir = (tmp.path / "frames").string();

  std::vector<render::Image> images;
  {
    py::gil_scoped_release release;
    if (rep) {  // the policy as `epinet render --policy` reads it: the files of `epinet learn --out`
      // The directory name is the overlay title ("policy result"), as `epinet render --policy result/result.json`.
      const std::string dir = (tmp.path / "result").string();
      WriteLearnOutputs(dir, *rep);
      job.policy = dir + "/result.json";
    }
    render::RunRenderJob(job);
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(job.out.frames_dir))
      if (e.path().extension() == ".png") files.push_back(e.path());
    std::sort(files.begin(), files.end());  // frame_000000.png, frame_000001.png, …
    for (const fs::path& f : files) images.push_back(render::ReadPng(f.string()));
  }
  const py::ssize_t N = static_cast<py::ssize_t>(images.size());
  py::array_t<std::uint8_t> out({N, static_cast<py::ssize_t>(height), static_cast<py::ssize_t>(width), py::ssize_t{3}});
  std::uint8_t* dst = out.mutable_data();
  const size_t frame = static_cast<size_t>(width) * height * 3;
  for (py::ssize_t i = 0; i < N; ++i) std::copy(images[i].rgb.begin(), images[i].rgb.end(), dst + i * frame);
  return out;
}
#endif

}  // namespace
}  // namespace epinet::python

PYBIND11_MODULE(epinet, m) {
  using namespace epinet;
  using namespace epinet::python;
  m.doc() =
      "epinet: episodically adapted network-based controllers (model-free LSPI on a quadratic\n"
      "Q-function; a network of n integrating units drives a plant). The functions run the same\n"
      "jobs as the `epinet` command line; configs take the keys of its JSON configs.";
  m.attr("__version__") = version();
  m.attr("git_commit") = git_commit();
  // MuJoCo warnings as one stderr line each instead of a MUJOCO_LOG.TXT in the working directory.
  RouteMujocoWarningsToStderr();

  auto& config_error = py::register_exception<ConfigError>(m, "ConfigError", PyExc_ValueError);
  config_error.doc() =
      "Bad input (config key, plant, backend, model, output directory): a ValueError whose message\n"
      "is the one line `epinet` prints after 'epinet: error: '.";

  py::class_<PyLearnResult>(m, "LearnResult",
                            "The outcome of epinet.learn: the learned policy, the known-model optimum it is\n"
                            "compared with, the problem and one record per iteration.")
      .def_property_readonly("status", [](const PyLearnResult& r) { return ToString(r.r().learn.status); },
                             "'converged', 'max_iter', 'diverged', 'rank_deficient' or 'fell'")
      .def_property_readonly("message", [](const PyLearnResult& r) { return r.r().learn.message; })
      .def_property_readonly("iterations_run", [](const PyLearnResult& r) { return r.r().learn.iterations; },
                             "episodes run")
      .def_property_readonly(
          "W", [](const PyLearnResult& r) -> const Eigen::MatrixXd& { return r.r().learn.W; },
          py::return_value_policy::reference_internal, "learned policy W, ndarray (n, n'), read-only view")
      .def_property_readonly(
          "W_star", [](const PyLearnResult& r) -> const Eigen::MatrixXd& { return r.r().W_star; },
          py::return_value_policy::reference_internal, "optimum W* of the reference map (lesioned as at the end)")
      .def_property_readonly(
          "W_star_paper", [](const PyLearnResult& r) -> const Eigen::MatrixXd& { return r.r().W_star_paper; },
          py::return_value_policy::reference_internal, "optimum of the paper's Euler model")
      .def_property_readonly("W_rel_err", [](const PyLearnResult& r) { return r.r().W_rel_err; },
                             "|W - W*|_F / |W*|_F")
      .def_property_readonly("J_ratio", [](const PyLearnResult& r) { return r.r().J_ratio; }, "J(W) / J*")
      .def_property_readonly("task_success", [](const PyLearnResult& r) { return r.r().task.success; })
      .def_property_readonly("task", &PyLearnResult::Task,
                             "the task check: success, final_error, cost, diverged and its noise-free\n"
                             "trajectory (T+1, n') on the learner's plant")
      .def_property_readonly("problem", [](const PyLearnResult& r) { return ProblemDict(r.r().problem); },
                             "the problem.json of the run: A, B (augmented paper model), Q, R, W0, b,\n"
                             "A_reference, B_reference (the map W* is computed for), … as ndarrays")
      .def_property_readonly("config",
                             [](const PyLearnResult& r) { return FromJson(SettingsToJson(r.r().problem.settings)); },
                             "the resolved settings (config.json of the run)")
      .def_property_readonly("iterations", &PyLearnResult::Iterations,
                             "one ndarray per column of iterations.csv (k, gamma, samples, W_rel_err, …)")
      .def_property_readonly("wall_s", [](const PyLearnResult& r) { return r.r().wall_s; },
                             "seconds of the C++ run (problem, learning, metrics, task check)")
      .def("to_dict", &PyLearnResult::ToDict, "result.json's content as a plain dict of ndarrays and numbers (its episode count as\n"
           "`iterations_run`), with `config`, `problem` and the per-iteration columns as `iterations`.")
      .def("save", &Save, "dir"_a,
           "Write config.json, problem.json, iterations.csv and result.json into DIR, the files of\n"
           "`epinet learn --out DIR` (the same writer).")
      .def("__repr__", [](const PyLearnResult& r) {
        const LearnReport& p = r.r();
        char err[32];
        std::snprintf(err, sizeof err, "%.3e", p.W_rel_err);
        return "<epinet.LearnResult " + p.problem.settings.plant + "/" +
               ToString(p.problem.settings.backend) + " " + ToString(p.learn.status) + " after " +
               std::to_string(p.learn.iterations) + " episodes, W_rel_err " + err + ">";
      });

  m.def(
      "learn",
      [](py::object plant, py::object backend, py::object config, py::object seed, py::object model,
         py::object joints, py::object actuators, py::kwargs keys) {
        return Learn({plant, backend, config, seed, model, joints, actuators, keys});
      },
      "plant"_a = py::none(), "backend"_a = py::none(), "config"_a = py::none(), "seed"_a = py::none(),
      "model"_a = py::none(), "joints"_a = py::none(), "actuators"_a = py::none(),
      R"doc(Learn W with Algorithm 1 and compare it with the known-model optimum W*, as `epinet learn`.

plant      "pointmass" | "cartpole" (or any plant kind the command line accepts)
backend    "linear" (the paper's Euler model) | "mujoco"
config     dict with the keys of a JSON config (n, dt, gamma, T, sigma2, tol, max_iter, W0,
           lesion, solver, theta0_max, strategy, ...), or the path of a JSON config file
seed       random seed (b, exploration noise, initial states)
model, joints, actuators   MuJoCo backend: MJCF file and mapping
**keys     any further config key, e.g. n=10, T=400, lesion={"units": [2], "at": "converged"}
The keyword arguments override the config's keys, as the command line's flags override --config.
Returns a LearnResult. Raises epinet.ConfigError (a ValueError) with the command line's message.
The GIL is released while learning.)doc");

  py::class_<PyPlant>(m, "Plant",
                      "The plant a learner run drives (Omega = [Psi; nu; x], u the network input), with\n"
                      "the readout b of its seed: the same maths as the learner's episodes.")
      .def_property_readonly("state_dim", [](const PyPlant& p) { return p.plant->state_dim(); }, "n' = 2m + n")
      .def_property_readonly("input_dim", [](const PyPlant& p) { return p.plant->input_dim(); }, "n")
      .def(
          "reset",
          [](PyPlant& p, py::handle omega0) {
            const Eigen::VectorXd x = ToVector(omega0, p.plant->state_dim(), "omega0");
            py::gil_scoped_release release;
            p.plant->Reset(x);
            return Eigen::VectorXd(p.plant->state());
          },
          "omega0"_a, "Start an episode from Omega0 (shape (n',)); returns the state.")
      .def(
          "step",
          [](PyPlant& p, py::handle u) {
            const Eigen::VectorXd v = ToVector(u, p.plant->input_dim(), "u");
            py::gil_scoped_release release;
            return Eigen::VectorXd(p.plant->Step(v));
          },
          "u"_a, "Advance one control period with network input u (shape (n,)); returns Omega_{t+1}.")
      .def_property_readonly("state", [](const PyPlant& p) { return Eigen::VectorXd(p.plant->state()); })
      .def(
          "set_lesion",
          [](PyPlant& p, py::handle units) { p.plant->SetLesion(ToIndexList(units, "units")); }, "units"_a,
          "Zero these columns of the readout b (paper Sec. III-C); [] restores the intact network.")
      .def(
          "task_initial_state",
          [](const PyPlant& p, double theta0_deg) { return TaskInitialState(p.problem, theta0_deg); },
          "theta0_deg"_a = 5.0, "The task check's start state (cart-pole: theta0, the rest 0).")
      .def_property_readonly("problem", [](const PyPlant& p) { return ProblemDict(p.problem); },
                             "the problem of the run (A, B, Q, R, W0, b, ...), as LearnResult.problem")
      .def("__repr__", [](const PyPlant& p) {
        return "<epinet.Plant " + p.problem.settings.plant + "/" +
               ToString(p.problem.settings.backend) + " state_dim=" + std::to_string(p.plant->state_dim()) +
               " input_dim=" + std::to_string(p.plant->input_dim()) + ">";
      });

  m.def(
      "make_plant",
      [](py::object plant, py::object backend, py::object config, py::object seed, py::object model,
         py::object joints, py::object actuators, py::kwargs keys) {
        return MakePlant({plant, backend, config, seed, model, joints, actuators, keys});
      },
      "plant"_a = py::none(), "backend"_a = py::none(), "config"_a = py::none(), "seed"_a = py::none(),
      "model"_a = py::none(), "joints"_a = py::none(), "actuators"_a = py::none(),
      R"doc(The Plant that `learn` with the same arguments would drive (same b, same backend).

Arguments as for learn. Raises epinet.ConfigError.)doc");

  m.def("linearize", &LinearizeModel, "model"_a = py::none(), "dt"_a = 0.1, "plant"_a = "cartpole",
        "joints"_a = py::none(), "actuators"_a = py::none(), "eps"_a = kLinearizeEps,
        R"doc(MuJoCo's linearisations of a model next to the paper's equations, as `epinet linearize`.

model      MJCF file (default: the shipped models/PLANT.xml)
dt         control period (a whole number of the model's timesteps)
Returns a dict: A_c, B_c, A_d_mujoco, B_d_mujoco, A_d_zoh, B_d_zoh, A_d_euler, B_d_euler
(ndarrays), rho, rel_diff, joints, actuators and, for a recognised structure, "paper".)doc");

#ifdef EPINET_WITH_RENDER
  m.def("render_frames", &RenderFrames, "plant"_a = py::none(), "policy"_a = py::none(), "width"_a = 160,
        "height"_a = 120, "seconds"_a = 2.0, "fps"_a = 30.0, "theta0_deg"_a = 5.0, "lesion"_a = py::none(),
        "camera"_a = "auto", "model"_a = py::none(), "config"_a = py::none(), "seed"_a = py::none(),
        R"doc(Render one noise-free episode of a policy on the MuJoCo plant, headless (OSMesa).

policy     a LearnResult, a result.json of `epinet learn` (or its directory), or None to learn
           first on the linear model (config, seed as `epinet render`)
Returns an ndarray (N, height, width, 3) of uint8, frames at fps of simulated time, as
`epinet render --frames` writes them.)doc");
#endif
}
