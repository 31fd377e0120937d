// Run settings: a struct whose defaults are the paper's values (docs/method.md §3, §4), read from
// and written to JSON so every run records exactly what it used.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "epinet/core/error.h"
#include "epinet/core/kinds.h"
#include "epinet/models/linear_model.h"
#include "epinet/learning/learn_result.h"
#include "epinet/learning/least_squares.h"
#include "epinet/learning/strategy.h"

namespace epinet {

using json = nlohmann::json;

// Default stop-rule tolerance of the cart-pole on the MuJoCo backend (the point mass is linear
// on MuJoCo too and keeps 1e-6). The plant is nonlinear, so the Bellman
// regression is no longer exact: its H fluctuates from episode to episode by the nonlinear
// remainder (cart-pole trained at θ0 ≤ 2°: ‖ΔH‖/‖H‖ ≈ 2e-4…2e-3 once converged, measured),
// and a tolerance below that floor only runs to max_iter.
constexpr double kMujocoTol = 1e-3;
// Discount annealing and lesion recovery on the MuJoCo cart-pole run through unstable closed
// loops; their data must stay in the pendulum's linear regime (at the paper's θ0 ≤ 10° a 5-step
// rollout of W = 0 reaches ~40° and the regression is meaningless). Their defaults there:
constexpr double kMujocoSmallSignalTheta0Deg = 0.01;
constexpr double kMujocoSmallSignalSigma2 = 1e-6;

// Resolve refuses runs whose regression (docs/method.md §2) would need more memory than this,
// estimated before anything is allocated: $EPINET_MAX_MEMORY_GB, else kDefaultMemoryLimitGB.
constexpr double kDefaultMemoryLimitGB = 8.0;
double MemoryLimitBytes();

// Generic MJCF plant (docs/method.md §9) defaults, per mapped joint type: the half-width of
// the initial pose spread (rad for a hinge, m for a slide) and the exploration variance are
// small-signal, so that the data stay in the model's linear regime and off its limits: at a
// generic operating point the model's second-order terms leave a floor on ‖ΔH‖/‖H‖ that scales
// with the signal (≈ 5e-5 at 1e-4, 5e-7 at 1e-6, measured); the stop rule's tolerance sits above
// it. Cost weights on Ψ and ν: the cart-pole's (ρ_θ = ρ_ω = 10 on a hinge, ρ_p = ρ_v = 1 on a
// slide); S = R = 2 as in both paper plants.
constexpr double kMjcfHingeSpread = 1e-6;
constexpr double kMjcfSlideSpread = 1e-6;
constexpr double kMjcfSigma2 = 1e-10;
constexpr double kMjcfHingeWeight = 10.0;
constexpr double kMjcfSlideWeight = 1.0;
constexpr double kMjcfNetworkWeight = 2.0;
constexpr double kMjcfTol = 1e-5;

// The initial policy W0 (docs/method.md §4): "zero", the cart-pole's "nominal" design, "paper"
// (W* of the paper's Euler model) or a given n × n' matrix.
enum class InitialPolicy { kZero, kNominal, kPaper, kMatrix };
const char* ToString(InitialPolicy w);

// What a run asks for: the keys of a JSON config, every one optional. The keys whose default
// depends on other keys (T, sigma2, tol, W0, theta0_max) stay unset until Resolve fills them.
struct Config {
  PlantKind plant = PlantKind::kPointMass;
  BackendKind backend = BackendKind::kLinear;  // linear: the paper's Euler model
  int n = 10;
  double dt = 0.1;
  double gamma = 0.99;
  std::optional<int> T;             // default: 500 point mass, 400 cart-pole
  std::optional<double> sigma2;     // default 0.01 (MuJoCo cart-pole with annealing/recovery: kMujocoSmallSignalSigma2)
  std::uint64_t seed = 1;
  std::optional<double> tol;        // default 1e-6 (MuJoCo cart-pole: kMujocoTol)
  int max_iter = 50;
  // Default: zero (point mass), nominal (cart-pole on the linear backend, docs/method.md §4),
  // paper (cart-pole on MuJoCo: the Euler-designed nominal W0 does not stabilise the sampled
  // nonlinear plant, the paper's own W* does, docs/method.md §6).
  std::optional<InitialPolicy> W0;
  Eigen::MatrixXd W0_matrix;        // n × n', with W0 = kMatrix
  std::optional<LesionSchedule> lesion;
  LstsqSolver solver = LstsqSolver::kAuto;
  double divergence_bound = 1e8;
  std::optional<double> theta0_max_deg;  // cart-pole D: θ0 ~ U(−θmax, θmax); default 10 (see kMujocoSmallSignalTheta0Deg)
  PointMassParams pointmass;
  Eigen::Vector2d target{1.0, 0.0};  // point-mass target p_T
  CartPoleParams cartpole;
  // Learner strategy (learning/strategy.h): keys strategy, recover, rollout_length, gamma0,
  // batch, episode_length.
  StrategySettings strategy;
  // MuJoCo backend (docs/method.md §6). The paper model's physics are then read out of the MJCF.
  std::string model;                   // MJCF file; "" = models/<plant>.xml
  std::vector<std::string> joints;     // mapped joints in order; empty = all, in model order
  std::vector<std::string> actuators;  // mapped actuators; empty = all, in model order
  double fall_angle_deg = 90.0;        // cart-pole on MuJoCo: |θ| beyond this ends a run as "fell"
  // Generic MJCF plant (plant "mjcf", docs/method.md §9).
  std::string keyframe;                // operating pose: this keyframe, "" = qpos0
  // Cost weights: empty = the per-joint-type default, one value = every entry, else one per
  // entry (m for qpos/qvel, n for x/u). initial_spread: half-width per mapped joint.
  std::vector<double> cost_qpos, cost_qvel, cost_x, cost_u, initial_spread;
  // Filled from the model before Resolve (backends' ResolveSettings), never from JSON.
  int joint_count = 2;
  int actuator_count = 0;
  std::vector<char> joint_is_hinge;    // per mapped joint
  bool plant_set = false;              // the config named a plant
  bool backend_set = false;            // the config named a backend
  bool strategy_set = false;           // the config named a strategy
};

// The complete settings of a run, every default filled in and checked (Resolve). Code below
// the command line takes them as `const Settings&`; to change a key, change the Config and
// resolve again.
struct Settings {
  PlantKind plant = PlantKind::kPointMass;
  BackendKind backend = BackendKind::kLinear;
  int n = 10;
  double dt = 0.1;
  double gamma = 0.99;
  int T = 500;
  double sigma2 = 0.01;
  std::uint64_t seed = 1;
  double tol = 1e-6;
  int max_iter = 50;
  InitialPolicy W0 = InitialPolicy::kZero;
  Eigen::MatrixXd W0_matrix;
  std::optional<LesionSchedule> lesion;
  LstsqSolver solver = LstsqSolver::kAuto;
  double divergence_bound = 1e8;
  double theta0_max_deg = 10.0;
  PointMassParams pointmass;
  Eigen::Vector2d target{1.0, 0.0};
  CartPoleParams cartpole;
  StrategySettings strategy;
  std::string model;
  std::vector<std::string> joints;
  std::vector<std::string> actuators;
  double fall_angle_deg = 90.0;
  // Generic MJCF plant: operating keyframe, cost weights (m, m, n, n), initial pose spread (m).
  std::string keyframe;
  Eigen::VectorXd cost_qpos, cost_qvel, cost_x, cost_u, initial_spread;
  int joint_count = 2;
  int actuator_count = 0;
  std::vector<char> joint_is_hinge;

  // Plant position dimension m: both paper plants have two coordinates (Ψ = [p1, p2] or [p, θ]);
  // the generic plant one per mapped joint.
  int m() const { return joint_count; }
  int state_dim() const { return 2 * m() + n; }
  int feature_count() const;  // p = (n'+n)(n'+n+1)/2
};

struct ResolveOptions {
  // Studies of the threshold T = p (docs/method.md §2) run under-determined regressions on
  // purpose; everywhere else T < p is refused.
  bool allow_underdetermined = false;
};

// Parses a JSON config on top of `base`; every key is optional.
// @throws ConfigError naming the offending key or value.
Config ConfigFromJson(const json& j, Config base = {});
// Every key ConfigFromJson accepts at the top level of a config, in the order of the README's table.
const std::vector<std::string>& ConfigKeys();
// Reads and parses FILE.  @throws ConfigError if it is missing or malformed.
Config ConfigFromFile(const std::string& path, Config base = {});
// Fills the defaults that depend on other keys (T, sigma2, tol, W0, theta0_max) and checks the
// whole: T ≥ p, shapes, ranges.  @throws ConfigError.
Settings Resolve(const Config& c, const ResolveOptions& options = {});

// The model-mapping rules of `epinet learn` once its flags are on top of the config, shared with
// the Python module: a model given without a plant (`model_without_plant`: a --model flag and no
// --plant) is the generic MJCF plant unless the config names one; the MJCF plant runs on MuJoCo
// unless a backend was named; a model, joints or actuators need the MuJoCo backend otherwise.
// @throws ConfigError.
void ApplyModelRules(Config& c, bool model_without_plant);
json SettingsToJson(const Settings& s);

}  // namespace epinet
