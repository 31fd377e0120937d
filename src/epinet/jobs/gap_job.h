// The nonlinear-vs-linearised gap study (`epinet gap`, docs/method.md §6): where does the linear
// theory stop holding on the real nonlinear cart-pole?
//
// Controllers: W* of the paper's Euler model, W* of MuJoCo's discrete linearisation, W learned
// on the linear model (paper settings), and W learned on MuJoCo for each training range
// θ0 ~ U(−θmax, θmax), θmax ∈ train_theta0_max. Each is run noise-free for T steps from
// θ0 ∈ {0, step, …, theta0_max} on the linear (paper Euler) model and on MuJoCo.
// "Balanced" = the episode ends with |θ_T| ≤ 0.5° without |θ| ever exceeding fall_angle and
// without diverging (the final-angle part of the task check of docs/method.md §4; its
// "within 10°" part is dropped, since the study's starts go far beyond 10°). The basin of a
// controller on a plant is the largest grid θ0 such that every start up to it balances.
//
// Open-loop table: θ after 0.5 s at zero force from θ0 ∈ {5, 10, 20, 30}° on MuJoCo, on its
// own exact linearisation (the ZOH of A_c, sampled every control period) and on the paper's
// Euler model, and the errors of the two linear predictions (docs/method.md §6).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "epinet/setup/settings.h"

namespace epinet {

struct GapSettings {
  double theta0_max_deg = 60.0;
  double theta0_step_deg = 0.5;
  std::vector<double> train_theta0_max_deg = {2.0, 5.0, 10.0};  // MuJoCo training ranges
  std::vector<double> trajectory_theta0_deg = {5.0, 10.0, 20.0, 30.0, 40.0};  // θ(t) in gap_trajectories.csv
  std::vector<double> openloop_theta0_deg = {5.0, 10.0, 20.0, 30.0};
  double openloop_horizon_s = 0.5;
  // Called after each episode of the grid with (done, total) episodes (a progress bar).
  std::function<void(long long, long long)> progress;
};

struct GapRow {
  double theta0_deg = 0.0;
  std::string controller, plant;
  bool success = false;
  double max_abs_theta_deg = 0.0;
  double cost = 0.0;
};

struct GapTrajectory {
  double theta0_deg = 0.0;
  std::string controller, plant;
  std::vector<double> theta_deg;  // θ_0 … (one per control step, until the end or a fall)
};

struct OpenLoopRow {
  double theta0_deg = 0.0;
  double mujoco_deg = 0.0, linearised_deg = 0.0, euler_deg = 0.0;
  double linearised_error_deg() const { return linearised_deg - mujoco_deg; }
  double euler_error_deg() const { return euler_deg - mujoco_deg; }
};

struct GapResult {
  std::string plant;  // the registered plant studied
  std::vector<GapRow> rows;
  std::vector<GapTrajectory> trajectories;
  std::vector<OpenLoopRow> openloop;
  nlohmann::json summary;  // gap.json: basins per controller and plant, training runs, settings
};

// `base` is the run's config (its backend is ignored: both are used; W0 takes each backend's
// default; the cart-pole's linear and paper-range MuJoCo runs train at θ0 ≤ 10°, the training
// runs at each of g.train_theta0_max_deg whatever the strategy).
// @throws ConfigError for a bad config, grid or model (as MujocoBackend).
GapResult RunGapStudy(const Config& base, const GapSettings& g);

// gap.csv, gap_trajectories.csv, openloop.csv and gap.json into dir (created), each atomically.
void WriteGapOutputs(const std::string& dir, const GapResult& r);

// Runs scripts/plot_gap.py with PythonInterpreter() (core/paths.h) to make dir/gap.png from the
// CSVs. Returns "" on success, else a one-line reason (no python3 or matplotlib, script failed);
// never throws: the CSV/JSON outputs stand without the plot.
std::string PlotGap(const std::string& dir);

// The open-loop divergence table and the basins, for stdout.
std::string GapSummary(const GapResult& r);

}  // namespace epinet
