// Run settings: one struct whose defaults are the paper's values (docs/method.md §3, §4), read from
// and written to JSON through one key table (config_keys.h), so every run records exactly what it
// used. A Config is what a run asks for: the same struct plus the set of keys it names; resolving
// it (plants/resolve.h) fills the defaults that depend on other keys and checks the whole.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "epinet/core/error.h"
#include "epinet/core/kinds.h"
#include "epinet/learning/learn_result.h"
#include "epinet/learning/least_squares.h"
#include "epinet/learning/strategy.h"
#include "epinet/models/linear_model.h"

namespace epinet {

using json = nlohmann::json;

// Resolve refuses runs whose regression (docs/method.md §2) would need more memory than this,
// estimated before anything is allocated: $EPINET_MAX_MEMORY_GB, else kDefaultMemoryLimitGB.
constexpr double kDefaultMemoryLimitGB = 8.0;
double MemoryLimitBytes();

// The initial policy W0 (docs/method.md §4): "zero", the plant's "nominal" design (where the
// plant has one), "paper" (W* of the paper's Euler model) or a given n × n' matrix.
enum class InitialPolicy { kZero, kNominal, kPaper, kMatrix };
const char* ToString(InitialPolicy w);

// The complete settings of a run. The learner's own loop settings (gamma, sigma2, T, tol,
// max_iter, divergence_bound, solver, lesion) are its PolicyIterationSettings part, handed to the
// learner as they are. Code below the command line takes `const Settings&` and never re-derives a
// default; to change a key, change the Config and resolve again.
struct Settings : PolicyIterationSettings {
  std::string plant = "pointmass";  // a registered plant (plants/registry.h)
  BackendKind backend = BackendKind::kLinear;
  int n = 10;
  double dt = 0.1;
  std::uint64_t seed = 1;
  InitialPolicy W0 = InitialPolicy::kZero;
  Eigen::MatrixXd W0_matrix;  // n × n', with W0 = kMatrix
  StrategySettings strategy;
  // The paper plants (docs/method.md §3, §4): the cart-pole's D, θ0 ~ U(−θmax, θmax), and the
  // physical parameters of both; the point mass's target p_T.
  double theta0_max_deg = 10.0;
  PointMassParams pointmass;
  Eigen::Vector2d target{1.0, 0.0};
  CartPoleParams cartpole;
  // MuJoCo backend (docs/method.md §6).
  std::string model;                   // MJCF file; "" = the plant's shipped model
  std::vector<std::string> joints;     // mapped joints in order; empty = the plant's default
  std::vector<std::string> actuators;  // mapped actuators; empty = all, in model order
  double fall_angle_deg = 90.0;        // a mapped hinge beyond this ends a run as "fell"
  // Generic MJCF plant (docs/method.md §9): operating keyframe ("" = qpos0), cost weights on
  // qpos/qvel (m entries once resolved), x/u (n entries), initial pose spread (m entries). Before
  // resolution a list may also hold one value (every entry) or none (the plant's default).
  std::string keyframe;
  std::vector<double> cost_qpos, cost_qvel, cost_x, cost_u, initial_spread;
  // Facts of the mapped model, filled by the plant when it resolves (never read from JSON).
  int joint_count = 2;
  int actuator_count = 0;
  std::vector<char> joint_is_hinge;  // per mapped joint
  std::vector<double> task_perturbation;  // per mapped joint: the task check's start (rad / m)
  std::vector<double> ctrl_room;  // per mapped actuator: distance of ctrl* to its ctrlrange (inf: unlimited)
  // How the plant derived its model-dependent defaults (value and reason per key; null for the
  // paper plants), written to result.json and the summary (never read from JSON).
  json derived;
  // The config keys this run uses (filled by Resolve); config.json writes null for the others.
  std::set<std::string> used;

  // Plant position dimension m: both paper plants have two coordinates (Ψ = [p1, p2] or [p, θ]);
  // the generic plant one per mapped joint.
  int m() const { return joint_count; }
  int state_dim() const { return 2 * m() + n; }
  int feature_count() const;  // p = (n'+n)(n'+n+1)/2
  // The learner's loop settings, as the learner takes them.
  const PolicyIterationSettings& learner() const { return *this; }
};

// What a run asks for: settings whose keys are set only where `given` names them; every other
// key keeps the paper's default or, where its default depends on other keys (T, sigma2, tol, W0,
// theta0_max, strategy), is filled by Resolve.
struct Config {
  Settings values;
  std::set<std::string> given;  // config keys set (dotted for physics.* and cost.*)
  // Keys given as null ("not used by this run", as config.json writes the keys of other plants
  // and backends): Resolve refuses one the resolved run uses.
  std::set<std::string> null_keys;

  bool Given(const std::string& key) const { return given.count(key) > 0; }
  // Sets one config key from a JSON value, checked exactly as the same key of a config file
  // (config_keys.h); a dotted key names an entry of an object key ("physics.mp", "cost.qpos").
  // @throws ConfigError naming the key.
  Config& Set(const std::string& key, const json& value);
};

struct ResolveOptions {
  // Studies of the threshold T = p (docs/method.md §2) run under-determined regressions on
  // purpose; everywhere else T < p is refused.
  bool allow_underdetermined = false;
  // A recorded config.json read back for another use (e.g. its b and shapes on another backend)
  // may hold keys the new context does not use; everywhere else such a key is refused.
  bool allow_unused_keys = false;
};

// The checks every plant's settings pass once their defaults are filled in: ranges, T against
// the p unknowns of the regression (`size_note` names the sizes in the message), W0's shape, the
// strategy's keys, the regression's memory and the lesioned units.  @throws ConfigError.
void CheckCommonSettings(const Settings& s, const ResolveOptions& options, const std::string& size_note);

// Expands a resolved weight list to `defaults.size()` entries (empty = `defaults`, one value =
// every entry).  @throws ConfigError naming `key` and `what` on another count.
std::vector<double> ExpandWeights(const std::vector<double>& v, const Eigen::VectorXd& defaults,
                                  const std::string& key, const std::string& what);

}  // namespace epinet
