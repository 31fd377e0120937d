// Regions of attraction (`epinet roa`, docs/roa.md): a 2-D slice of initial states of a plant on
// MuJoCo, each controller run noise-free from every grid point on MuJoCo and on MuJoCo's own
// discrete linearisation (the linear theory's prediction, with the model's control limits), and
// inner estimates certified by sampling: the largest sublevel set of V(Ω) = Ω'PΩ on which V
// decreases along MuJoCo's one-period map at every sampled state, for P from the known model
// (the closed loop's Lyapunov equation on the linearisation) and for P from the learned
// Q-function H (model-free: V(Ω) = [Ω; WΩ]' H [Ω; WΩ]).
//
// A sampled certificate is evidence, not a proof: between the samples V may rise. A grid point
// inside a certified set that does not return is counted (inside_not_returned) and is a bug.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "epinet/setup/settings.h"

namespace epinet {

// One axis of the slice: a coordinate of Ω ("qpos:JOINT" or "qvel:JOINT") in display units.
struct RoaAxis {
  std::string name;     // "qpos:hinge"
  int index = -1;       // Ω index
  std::string unit;     // deg, deg/s, m, m/s
  double scale = 1.0;   // Ω units per display unit (π/180 for deg)
  double lo = 0, hi = 0;  // display units
};

// A controller given in memory (a study's learned W), run on the study's own problem.
struct RoaPolicy {
  std::string name;
  Eigen::MatrixXd W;
  std::optional<Eigen::MatrixXd> H;  // its learned Q-function, for the model-free certificate
};

struct RoaSettings {
  // Two "qpos:JOINT" / "qvel:JOINT" (JOINT a mapped joint's name or #k, its index in the
  // mapping); empty = the plant's default slice.
  std::vector<std::string> axes;
  // Display-unit ranges [lo, hi] of the axes; nullopt = the default (docs/roa.md).
  std::optional<std::pair<double, double>> x_range, y_range;
  int points = 41;       // grid points per axis
  int samples = 4000;    // full-state samples per certificate
  std::vector<std::string> policies;  // result.json files of epinet learn (MuJoCo runs)
  std::vector<RoaPolicy> given;       // after the files
  bool stars = true;                  // W* of MuJoCo's linearisation (and of the paper's model)
  int jobs = 0;          // threads (0 = hardware concurrency); results do not depend on it
  // Called with (done, total) grid episodes.
  std::function<void(long long, long long)> progress;
};

struct RoaPoint {
  int ix = 0, iy = 0;
  double x = 0, y = 0;       // display units
  std::string outcome;       // returned, fell, diverged, limit, stayed
  double time_to_return = 0; // s (returned only; else NaN)
  long limit_steps = 0;      // control steps with a clamped control or an active joint limit
};

struct RoaCertificate {
  std::string controller, source;   // source: "lyapunov" (known model) or "learned_H"
  bool available = false;           // P exists and is positive definite
  std::string why_not;              // when not available
  bool decreases_on_linearisation = false;  // A_cl' P A_cl − P ≺ 0 on MuJoCo's linearisation
  double level = 0;                 // certified: V < level
  bool at_sampled_bound = false;    // no violation up to the largest sampled level
  double max_sampled_level = 0;
  // Samples of MuJoCo's one-period map: the slice's grid starts, every transition of their
  // episodes, and the full-state samples; violations among them.
  long samples_slice = 0, samples_trajectory = 0, samples_full = 0, violations = 0;
  double slice_fraction = 0, basin_fraction = 0;
  long inside = 0, inside_not_returned = 0;
  double ellipse_area = 0;          // display units² (the slice through {V < level})
  Eigen::Matrix2d P_slice = Eigen::Matrix2d::Zero();  // P on the slice, display units
};

struct RoaController {
  std::string name, source;
  Eigen::MatrixXd W;
  std::vector<RoaPoint> mujoco, linearised;  // row-major over (iy, ix)
};

struct RoaResult {
  RoaAxis x, y;
  int points = 0;
  double dt = 0;
  int steps = 0;
  std::vector<RoaController> controllers;
  std::vector<RoaCertificate> certificates;
  nlohmann::json summary;  // roa.json
};

// The value matrix of policy W under the Q-function H: V(Ω) = [Ω; WΩ]' H [Ω; WΩ] = Ω' P Ω with
// P = [I; W]' H [I; W] (symmetrised). For H = H_W of the known model it is P_W.
// @throws std::invalid_argument unless H is (n'+n) × (n'+n) for W n × n'.
Eigen::MatrixXd ValueFromQFunction(const Eigen::MatrixXd& H, const Eigen::MatrixXd& W);

// The axes of `g` (or the plant's default slice) resolved against the config's plant and model.
// @throws ConfigError for an unknown axis, a joint that is not mapped, a bad range or grid.
std::pair<RoaAxis, RoaAxis> ResolveRoaAxes(const Config& base, const RoaSettings& g);

// @throws ConfigError for a bad config, model, policy, axis or grid.
RoaResult RunRoa(const Config& base, const RoaSettings& g);

// roa.csv (every grid point), roa_summary.csv (per controller and plant), certificates.csv and
// roa.json into dir (created), each atomically.
void WriteRoaOutputs(const std::string& dir, const RoaResult& r);
// scripts/plot_roa.py: roa.png and roa.svg from the outputs; "" or a one-line reason.
std::string PlotRoa(const std::string& dir);
std::string RoaSummaryText(const RoaResult& r);

}  // namespace epinet
