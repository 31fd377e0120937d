// MJCF models of the paper's plants (docs/method.md §6): loading with MuJoCo's own error message
// turned into ConfigError, and the mapping of a model's joints and actuators onto Ψ, ν and F.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>


namespace epinet {

// A compiled model, shared by every plant, lineariser and recorder that uses it (read-only).
using MjModelPtr = std::shared_ptr<const mjModel>;

struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

// Loads and compiles an MJCF file.
// @throws ConfigError if the file is missing or unreadable, or MuJoCo rejects it (the message
//         is MuJoCo's own, prefixed with the path).
MjModelPtr LoadMujocoModel(const std::string& path);

// mj_makeData.  @throws std::runtime_error if MuJoCo cannot allocate it.
MjDataPtr MakeMujocoData(const mjModel* m);

// Which scalar joints carry the plant's coordinates and which actuators receive the force:
// Ψ_i = qpos[qpos_adr[i]] − origin_i, ν_i = qvel[dof_adr[i]], ctrl[actuators[j]] = F_j.
struct JointMapping {
  std::vector<int> joints;      // m joint ids (slide or hinge)
  std::vector<int> qpos_adr;    // m
  std::vector<int> dof_adr;     // m
  std::vector<int> actuators;   // a actuator ids
  std::vector<std::string> joint_names, actuator_names;
  int m() const { return static_cast<int>(joints.size()); }
  int a() const { return static_cast<int>(actuators.size()); }
};

// Resolves joint and actuator names; an empty list takes all of them in model order. "#k" names
// object k (as MujocoName prints one without a name) unless an object is named "#k" itself.
// expected_m / expected_a (−1 = any) are the counts the plant needs.
// @throws ConfigError for an unknown name, a joint that is not a slide or hinge, a name listed
//         twice, or a count that does not fit the plant.
JointMapping ResolveMapping(const mjModel* m, const std::vector<std::string>& joints,
                            const std::vector<std::string>& actuators, int expected_m = -1,
                            int expected_a = -1);

// N = dt / timestep, the substeps of one control period.
// @throws ConfigError if the model's timestep does not divide dt (to 1e-9 relative).
// At most this many MuJoCo steps per control period (a timestep of 1e-9 s or dt = 1e6 s would
// otherwise run for hours); SubstepCount refuses more.
constexpr int kMaxSubsteps = 100000;
int SubstepCount(const mjModel* m, double dt);

// The joint types (mjJNT_SLIDE / mjJNT_HINGE) a plant needs in its first mapped joints, in
// order; `plant` names it and its structure in the message, e.g. "the cartpole (cart: slide, pole:
// hinge)".  @throws ConfigError naming the first joint of another type.
void CheckJointTypes(const mjModel* m, const JointMapping& map, const std::vector<int>& types,
                     const std::string& plant);

// Routes MuJoCo's warnings to stderr as one line "epinet: MuJoCo warning: …" instead of its
// default (stdout plus a MUJOCO_LOG.TXT in the working directory). Process-wide: the command
// line calls it before any subcommand can load a model; tests install their own handlers.
// MuJoCo's fatal errors (mju_error: an internal inconsistency, out of memory) become one line
// "epinet: MuJoCo error: …" on stderr and exit status 1, instead of MuJoCo's default (a log file
// and exit without a message on stderr).
void RouteMujocoWarningsToStderr();
// --quiet: the routed warnings are counted, not shown (nor the summary at exit); errors still are.
void SetMujocoWarningsQuiet(bool quiet);

// For batch work (epinet reproduce) where diverging policies are expected and detected from the
// state: MuJoCo's warnings are counted, not printed (fatal errors as above).
void CountMujocoWarnings();
long MujocoWarningCount();

// "name" of object `id` of type `type`, or "#id" if it has none.
std::string MujocoName(const mjModel* m, int type, int id);

}  // namespace epinet
