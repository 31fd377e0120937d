// A plant, as one registered type: everything that differs between the paper's point mass, its
// cart-pole and a generic MJCF model lives in one implementation of PlantSpec per plant
// (plants/pointmass.cc, cartpole.cc, mjcf.cc), found by name in the one registry
// (plants/registry.h). Code outside those files asks the spec and never branches on the plant.
//
// A spec supplies, in the order a run needs them:
//   settings   its defaults (T, sigma2, tol, W0, theta0_max, strategy), checks and used keys;
//   problem    the continuous model, the cost Q, R, the initial-state distribution D, W0 rules;
//   task       the task start, the task check and its fields in result.json and the summary;
//   MuJoCo     the joint mapping, the operating point, the paper model read out of the MJCF, the
//              origin of Ψ and the fall rule;
//   studies    the gap study's axis, the coordinates of a trajectory plot, the render view.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "epinet/core/plant.h"
#include "epinet/core/plant_view.h"
#include "epinet/models/linear_model.h"
#include "epinet/mujoco/linearize.h"
#include "epinet/mujoco/model.h"
#include "epinet/mujoco/operating_point.h"
#include "epinet/setup/settings.h"

namespace epinet {

struct Problem;
struct TaskOutcome;

// What the MuJoCo backend knows of its model once loaded, mapped and linearised.
struct MujocoModelInfo {
  std::string path;
  const mjModel* model = nullptr;
  JointMapping map;
  OperatingPoint op;
  MujocoLinearization lin;
};

// The paper's equations evaluated with the physics read out of an MJCF model of a plant's
// structure (docs/method.md §6).
struct PaperModelReadout {
  ContinuousPlant continuous;  // input = ctrl of the mapped actuators
  nlohmann::json parameters;   // the read-out physical parameters
  nlohmann::json force_gain;   // ∂F/∂ctrl per actuator (a number for one actuator)
  std::string unmodelled;      // dynamics the paper's equations lack ("" if none)
  // Axis-sign convention under which the comparison with MuJoCo's linearisation holds (+1/−1 on
  // the hinge coordinate and on the input).
  int hinge_sign = 1, input_sign = 1;
};

// The one-dimensional grid of initial states of `epinet gap` for a paper plant.
struct GapAxis {
  bool sweep = false;            // false: the task start only (a sanity check, no gap expected)
  int coordinate = -1;           // Ω index swept (with sweep)
  std::string quantity = "";     // what a trajectory records, e.g. "theta_deg"
  std::vector<double> train_ranges;  // theta0_max of the controllers learned on MuJoCo; empty = one, the plant's default
  double train_range_linear = 0;     // theta0_max of the linear and W* runs (0 = the plant's default)
  std::string success_rule;      // gap.json's description of a success
};

// The default slice of the region-of-attraction study (`epinet roa`, docs/roa.md): two Ω indices
// and their half ranges in display units: deg (/s) for a hinge, m (/s) for a slide (0 = derived from
// the open loop's least stable mode).
struct RoaSlice {
  int x = 0, y = 1;
  double x_half = 0, y_half = 0;
};

class PlantSpec {
 public:
  virtual ~PlantSpec() = default;

  // ---- identity ----------------------------------------------------------------------------
  virtual const char* name() const = 0;         // the config's "plant"
  virtual const char* description() const = 0;  // one phrase for --help
  // One of the paper's own plants (reproduce and demo run these).
  virtual bool paper_plant() const { return true; }
  // Takes any MJCF model given by the user (the default plant of a --model without --plant).
  virtual bool takes_any_model() const { return false; }
  // Simulated on the linear backend too (else MuJoCo only).
  virtual bool has_linear_model() const { return true; }
  // Has an unstable open loop: W0 = 0 is not admissible; lesion recovery and annealing from zero
  // are studied on it.
  virtual bool open_loop_unstable() const { return false; }
  // The range of initial angles (deg) the paper-plant studies train at on MuJoCo, when the
  // paper's range does not learn there (docs/method.md §6); nullopt = the paper's.
  virtual std::optional<double> mujoco_training_theta0_max() const { return std::nullopt; }

  // ---- settings ----------------------------------------------------------------------------
  // Fills the defaults that depend on other keys, checks the plant's own keys and records the
  // keys the run uses in s.used (the generic plant also loads its model to count the mapped
  // joints). Called by Resolve (plants/resolve.h) after the common keys are in `s`.
  // @throws ConfigError.
  virtual void Resolve(const Config& c, Settings& s, const ResolveOptions& options) const = 0;
  // The plant's dependent defaults for --help ("T 500, W0 zero, ...").
  virtual std::string DefaultsHelp() const = 0;

  // ---- problem -----------------------------------------------------------------------------
  // The continuous model (its a columns give b's rows), the cost and D.
  virtual void BuildModel(const Settings& s, Problem& problem) const = 0;
  // Whether the problem's W0 is built when the problem is (else the backend builds it once it
  // knows the model).
  virtual bool builds_W0_with_problem() const { return true; }
  // W0 "nominal" (docs/method.md §4); nullopt if the plant has no nominal design.
  virtual bool has_nominal_W0() const { return false; }
  virtual std::optional<Eigen::MatrixXd> NominalW0(const Problem& problem) const;

  // ---- task --------------------------------------------------------------------------------
  // The task's start state; `amplitude` is the cart-pole's θ0 (deg) where the plant has one.
  virtual Eigen::VectorXd TaskStart(const Problem& problem, double amplitude) const = 0;
  // The default amplitude of TaskStart (the cart-pole's 5°).
  virtual double task_amplitude() const { return 0.0; }
  // The noise-free episode of the task check from TaskStart (at `amplitude` instead of the task's
  // own, where the plant has one: the checks of a study from other starts), judged.
  virtual TaskOutcome RunTaskCheck(const Problem& problem, Plant& plant, const Eigen::MatrixXd& W,
                                   std::optional<double> amplitude = std::nullopt) const = 0;
  // result.json's "task" (the plant's fields; cost and diverged are added by the caller).
  virtual nlohmann::json TaskJson(const Problem& problem, const TaskOutcome& task) const = 0;
  // The summary's "task" line, without the leading label.
  virtual std::string TaskLine(const Problem& problem, const TaskOutcome& task) const = 0;
  // Control steps of the task episode (and of a perturbation study's episodes).
  virtual int task_steps(const Settings& s) const { return s.T; }
  // A perturbation has returned when the final |Ψ| is within this fraction of it (the generic
  // task's criterion; the joint gap study uses it).
  virtual double return_fraction() const { return 0.01; }
  // The plant counts limit activity per iteration (iterations.csv columns, result.json "limits").
  virtual bool reports_limits() const { return false; }

  // ---- MuJoCo ------------------------------------------------------------------------------
  // The plant's shipped MJCF ("" = none: a model must be given).
  virtual std::string DefaultModelPath() const;
  // The mapped joints and actuators.  @throws ConfigError for a mapping that does not fit.
  virtual JointMapping MapModel(const mjModel* m, const Settings& s) const = 0;
  // The operating point (qpos0 and zero control, refined to an equilibrium for the generic plant).
  virtual OperatingPoint OperatingPointOf(const mjModel* m, const Settings& s) const;
  // The plant runs about its operating point (pose and control) rather than qpos0 and zero ctrl.
  virtual bool holds_operating_point() const { return false; }
  // The paper's equations from the physics read out of a model of this plant's structure;
  // nullopt if the mapping does not have the structure.  @throws ConfigError if the joint types
  // fit but the rest does not. `linearisation`: MuJoCo's, for a sign-convention match.
  virtual std::optional<PaperModelReadout> ReadPaperModel(const mjModel* m, const JointMapping& map,
                                                          const ContinuousPlant* linearisation = nullptr) const;
  // The physical parameters of a readout into the settings (what the run then records).
  virtual void ApplyReadout(const PaperModelReadout& r, Settings& s) const { (void)r, (void)s; }
  // Completes the problem on MuJoCo: the paper model (from the readout, or the linearisation for
  // the generic plant) and the plant's part of backend_info.
  virtual void PrepareMujoco(Problem& problem, const MujocoModelInfo& info, nlohmann::json& backend_info) const;
  // qpos of the mapped joints where Ψ = 0.
  virtual Eigen::VectorXd Origin(const Problem& problem, const MujocoModelInfo& info) const;
  // Ends a run, an episode or a study's trajectory as "fell" (empty = never).
  virtual std::function<bool(const Eigen::VectorXd&)> Fell(const Settings& s) const;

  // ---- studies and views -------------------------------------------------------------------
  virtual GapAxis Gap() const { return {}; }
  // The gap study's per-step quantity (theta in degrees, a distance) and its success rule.
  virtual double GapQuantity(const Settings& s, const Eigen::VectorXd& Omega) const;
  virtual bool GapSuccess(const Settings& s, const Eigen::VectorXd& Omega_T) const;
  // The region-of-attraction study: the default slice (nullopt: the coordinates of the least
  // stable open-loop mode, docs/roa.md), and whether the state at the end of a noise-free episode
  // has returned (default: every mapped hinge within 0.5 deg and every slide within 5 mm of the
  // operating point), with the rule in words.
  virtual std::optional<RoaSlice> DefaultRoaSlice(const Settings& s) const;
  virtual bool Returned(const Settings& s, const Eigen::VectorXd& Omega) const;
  virtual std::string ReturnRule() const;
  // The names of the plant's m positions and m velocities in Ω on the linear model (default
  // p1 … pm, v1 … vm; the cart-pole's p, theta, v, omega). MuJoCo runs name their joints.
  virtual std::pair<std::vector<std::string>, std::vector<std::string>> CoordinateNames(int m) const;
  // The two plant coordinates of a trajectory plot (e.g. p1, p2 or p, θ in degrees).
  virtual std::pair<double, double> PlotCoordinates(const Problem& problem, const Eigen::VectorXd& Omega) const;
  // What the renderer shows (overlays, decorations, framing).
  virtual PlantView View(const Problem& problem, const MujocoModelInfo& info) const = 0;
  // Simulated seconds of a rendered episode by default, and per episode of a rendered learning run.
  virtual double render_seconds() const { return 8.0; }
  virtual double learning_clip_seconds() const { return 4.0; }
  // A rendered episode's one-line verdict from its frames' qpos (`fell`: it was cut).
  virtual std::string DescribeEpisode(const Problem& problem, const MujocoModelInfo& info,
                                      const std::vector<Eigen::VectorXd>& qpos, bool fell) const = 0;
  // The start of a rendered policy episode, when it is not the task start (the generic plant
  // scales its task start into view): nullopt = TaskStart(amplitude).
  virtual std::optional<Eigen::VectorXd> RenderStart(const Problem& problem, const MujocoModelInfo& info,
                                                     Plant& plant, const Eigen::MatrixXd& W, int steps,
                                                     std::optional<double> amplitude) const;
};

}  // namespace epinet
