// Run settings: a struct whose defaults are the paper's values (SPEC §3, §4), read from and
// written to JSON so every run records exactly what it used.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "linear_model.h"
#include "policy_iteration.h"
#include "strategy.h"

namespace epinet {

using json = nlohmann::json;

// Bad user input (config, flags, models). The CLI turns it into exit status 2.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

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

struct Settings {
  std::string plant = "pointmass";  // "pointmass" | "cartpole"
  std::string backend = "linear";   // "linear" (the paper's Euler model)
  int n = 10;
  double dt = 0.1;
  double gamma = 0.99;
  int T = 0;  // 0 = the plant's paper value (500 point mass, 400 cart-pole)
  double sigma2 = 0.01;  // MuJoCo cart-pole with annealing/recovery: kMujocoSmallSignalSigma2 unless given
  bool sigma2_given = false;
  std::uint64_t seed = 1;
  double tol = 1e-6;  // stop rule; MuJoCo cart-pole: kMujocoTol unless the config sets it
  bool tol_given = false;  // the config set "tol"
  int max_iter = 50;
  // "default" resolves to "zero" (point mass), "nominal" (cart-pole on the linear backend,
  // SPEC §4) or "paper" (cart-pole on MuJoCo: the Euler-designed nominal W0 does not stabilise
  // the sampled nonlinear plant, the paper's own W* does, SPEC §6);
  // "matrix" uses W0_matrix (n × n').
  std::string W0 = "default";
  Eigen::MatrixXd W0_matrix;
  std::optional<LesionSchedule> lesion;
  LstsqSolver solver = LstsqSolver::kQR;
  double divergence_bound = 1e8;
  double theta0_max_deg = 10.0;  // cart-pole D: θ0 ~ U(−θmax, θmax) (see kMujocoSmallSignalTheta0Deg)
  bool theta0_max_given = false;
  PointMassParams pointmass;
  Eigen::Vector2d target{1.0, 0.0};  // point-mass target p_T
  CartPoleParams cartpole;
  // Learner strategy (strategy.h): "paper" = Algorithm 1 (default), "anneal", "reuse"; keys
  // strategy, recover, rollout_length, gamma0, batch, episode_length.
  StrategySettings strategy;
  // MuJoCo backend (SPEC §6). The paper model's physics are then read out of the MJCF.
  std::string model;                   // MJCF file; "" = models/<plant>.xml
  std::vector<std::string> joints;     // mapped joints in order; empty = all, in model order
  std::vector<std::string> actuators;  // mapped actuators; empty = all, in model order
  double fall_angle_deg = 90.0;        // cart-pole on MuJoCo: |θ| beyond this ends a run as "fell"

  int m() const { return 2; }
  int state_dim() const { return 2 * m() + n; }
  int feature_count() const;  // p = (n'+n)(n'+n+1)/2
};

// Parses a JSON config on top of `base`; every key is optional.
// @throws ConfigError naming the offending key or value.
Settings SettingsFromJson(const json& j, Settings base = {});
// Reads and parses FILE.  @throws ConfigError if it is missing or malformed.
Settings SettingsFromFile(const std::string& path, Settings base = {});
// Fills plant-dependent defaults (T, W0) and checks the whole: T ≥ p, shapes, ranges.
// @throws ConfigError.
void ResolveSettings(Settings& s);
json SettingsToJson(const Settings& s);

}  // namespace epinet
