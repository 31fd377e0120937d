// The simulation backends a run can use, as an enum, and the one place that maps their names.
// (Plants are registered specs, found by name: plants/registry.h.)
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

namespace epinet {

// Where the plant is simulated: the paper's linear Euler model, or a MuJoCo model.
enum class BackendKind { kLinear, kMujoco };

const char* ToString(BackendKind k);  // "linear", "mujoco"
// @throws ConfigError naming the value and the choices.
BackendKind ParseBackendKind(const std::string& name);

inline std::ostream& operator<<(std::ostream& o, BackendKind k) { return o << ToString(k); }

// JSON (config.json, problem.json, gap.json) holds the names, never the enum values.
NLOHMANN_JSON_SERIALIZE_ENUM(BackendKind, {{BackendKind::kLinear, "linear"}, {BackendKind::kMujoco, "mujoco"}})

}  // namespace epinet
