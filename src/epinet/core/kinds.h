// The kinds of things a run is made of, as enums, and the one place that maps their names.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

namespace epinet {

// The paper's two plants (docs/method.md §3, §4) and the generic MJCF plant (§9: any model's
// slide/hinge joints about an operating point, MuJoCo backend only).
enum class PlantKind { kPointMass, kCartPole, kMjcf };
// Where the plant is simulated: the paper's linear Euler model, or a MuJoCo model.
enum class BackendKind { kLinear, kMujoco };

const char* ToString(PlantKind k);    // "pointmass", "cartpole", "mjcf"
const char* ToString(BackendKind k);  // "linear", "mujoco"
// @throws ConfigError naming the value and the choices.
PlantKind ParsePlantKind(const std::string& name);
BackendKind ParseBackendKind(const std::string& name);
// Every plant's name, for command-line choices.
std::vector<std::string> PlantNames();

inline std::ostream& operator<<(std::ostream& o, PlantKind k) { return o << ToString(k); }
inline std::ostream& operator<<(std::ostream& o, BackendKind k) { return o << ToString(k); }

// JSON (config.json, problem.json, gap.json) holds the names, never the enum values.
NLOHMANN_JSON_SERIALIZE_ENUM(PlantKind, {{PlantKind::kPointMass, "pointmass"},
                                        {PlantKind::kCartPole, "cartpole"},
                                        {PlantKind::kMjcf, "mjcf"}})
NLOHMANN_JSON_SERIALIZE_ENUM(BackendKind, {{BackendKind::kLinear, "linear"}, {BackendKind::kMujoco, "mujoco"}})

}  // namespace epinet
