#include "epinet/plants/plant_spec.h"

#include <cmath>

#include "epinet/core/error.h"
#include "epinet/core/format.h"
#include "epinet/core/math.h"
#include "epinet/known_model/lqr.h"
#include "epinet/core/paths.h"
#include "epinet/mujoco/physics.h"
#include "epinet/plants/problem.h"

namespace epinet {
namespace {

constexpr double kReturnedHingeDeg = 0.5;  // the cart-pole's final-angle tolerance, for every hinge
constexpr double kReturnedSlide = 0.005;   // m

}  // namespace

std::optional<Eigen::MatrixXd> PlantSpec::NominalW0(const Problem& problem) const {
  (void)problem;
  return std::nullopt;
}

std::string PlantSpec::DefaultModelPath() const { return ModelFile(std::string(name()) + ".xml"); }

OperatingPoint PlantSpec::OperatingPointOf(const mjModel* m, const Settings& s) const {
  (void)s;
  return StartingPoint(m, "");
}

std::optional<PaperModelReadout> PlantSpec::ReadPaperModel(const mjModel* m, const JointMapping& map,
                                                           const ContinuousPlant* linearisation) const {
  (void)m, (void)map, (void)linearisation;
  return std::nullopt;
}

// The paper plants on MuJoCo (docs/method.md §6): the paper's model is forward Euler of the
// paper's equations with the physics read out of the MJCF (also written into the settings), or
// of the config's physics when the model does not have the plant's structure.
void PlantSpec::PrepareMujoco(Problem& pr, const MujocoModelInfo& info, nlohmann::json& backend) const {
  Settings& s = pr.settings;
  bool from_model = false;
  try {
    if (const std::optional<PaperModelReadout> r = ReadPaperModel(info.model, info.map)) {
      pr.continuous = r->continuous;
      ApplyReadout(*r, s);
      backend["force_gain"] = r->force_gain;
      backend["unmodelled"] = r->unmodelled;
      from_model = true;
    }
  } catch (const ConfigError& e) {
    backend["unmodelled"] = std::string("not the paper's structure: ") + e.what();
  }
  backend["paper_physics_from"] = from_model ? "model" : "config";
  pr.paper = DiscretizeEuler(pr.continuous, s.dt);
  backend["rho_A_d_paper"] = SpectralRadius(pr.paper.Ad);
  backend["rel_diff_paper_vs_mujoco"] = RelativeDifference(pr.paper, info.lin.mujoco);
}

Eigen::VectorXd PlantSpec::Origin(const Problem& pr, const MujocoModelInfo& info) const {
  (void)pr;
  Eigen::VectorXd origin(info.map.m());
  for (int i = 0; i < info.map.m(); ++i) origin(i) = info.model->qpos0[info.map.qpos_adr[i]];
  return origin;
}

std::function<bool(const Eigen::VectorXd&)> PlantSpec::Fell(const Settings& s) const {
  (void)s;
  return {};
}

double PlantSpec::GapQuantity(const Settings& s, const Eigen::VectorXd& Omega) const {
  (void)s, (void)Omega;
  return 0.0;
}

bool PlantSpec::GapSuccess(const Settings& s, const Eigen::VectorXd& Omega_T) const {
  (void)s, (void)Omega_T;
  return false;
}

std::optional<RoaSlice> PlantSpec::DefaultRoaSlice(const Settings& s) const {
  (void)s;
  return std::nullopt;
}

bool PlantSpec::Returned(const Settings& s, const Eigen::VectorXd& Omega) const {
  for (int i = 0; i < s.m(); ++i) {
    const bool hinge = i < static_cast<int>(s.joint_is_hinge.size()) && s.joint_is_hinge[i];
    if (!(std::abs(Omega(i)) <= (hinge ? kReturnedHingeDeg * kDeg : kReturnedSlide))) return false;
  }
  return true;
}

std::string PlantSpec::ReturnRule() const {
  return Format("every mapped hinge within %g deg and every slide within %g m of the operating point at the end",
                kReturnedHingeDeg, kReturnedSlide);
}

std::pair<std::vector<std::string>, std::vector<std::string>> PlantSpec::CoordinateNames(int m) const {
  std::pair<std::vector<std::string>, std::vector<std::string>> out;
  for (int i = 0; i < m; ++i) {
    out.first.push_back("p" + std::to_string(i + 1));
    out.second.push_back("v" + std::to_string(i + 1));
  }
  return out;
}

std::pair<double, double> PlantSpec::PlotCoordinates(const Problem& pr, const Eigen::VectorXd& Omega) const {
  (void)pr;
  return {Omega(0), Omega(1)};
}

std::optional<Eigen::VectorXd> PlantSpec::RenderStart(const Problem& pr, const MujocoModelInfo& info, Plant& plant,
                                                      const Eigen::MatrixXd& W, int steps,
                                                      std::optional<double> amplitude) const {
  (void)pr, (void)info, (void)plant, (void)W, (void)steps, (void)amplitude;
  return std::nullopt;
}

}  // namespace epinet
