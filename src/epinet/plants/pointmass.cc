#include "epinet/plants/pointmass.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "epinet/core/error.h"
#include "epinet/core/math.h"
#include "epinet/mujoco/physics.h"
#include "epinet/plants/problem.h"
#include "epinet/core/format.h"

namespace epinet {
namespace {

class PointMass final : public PlantSpec {
 public:
  const char* name() const override { return "pointmass"; }
  const char* description() const override { return "the paper's point mass driven to a target"; }

  void Resolve(const Config& c, Settings& s, const ResolveOptions& options) const override {
    if (!c.Given("T")) s.T = 500;
    if (!c.Given("sigma2")) s.sigma2 = 0.01;
    if (!c.Given("tol")) s.tol = 1e-6;
    if (!c.Given("W0")) s.W0 = InitialPolicy::kZero;
    if (!(s.pointmass.mass > 0)) throw ConfigError("physics.mass must be positive");
    CheckCommonSettings(s, options, " (n = " + std::to_string(s.n) + ")");
    s.used.insert({"target", "physics.lambda_v", "physics.mass"});
    if (s.backend == BackendKind::kMujoco) s.used.insert({"model", "joints", "actuators"});
  }
  std::string DefaultsHelp() const override { return "T 500, sigma2 0.01, tol 1e-6, W0 zero"; }

  void BuildModel(const Settings& s, Problem& pr) const override {
    const int ns = s.state_dim();
    pr.continuous = PointMassContinuous(s.pointmass);
    pr.cost = PointMassCost(s.n);
    pr.D.mean = Eigen::VectorXd::Zero(ns);
    pr.D.mean.head(2) = -s.target;
    pr.D.half_width = Eigen::VectorXd::Zero(ns);
  }

  Eigen::VectorXd TaskStart(const Problem& pr, double) const override {
    Eigen::VectorXd Omega0 = Eigen::VectorXd::Zero(pr.settings.state_dim());
    Omega0.head(2) = -pr.settings.target;
    return Omega0;
  }
  TaskOutcome RunTaskCheck(const Problem& pr, Plant& plant, const Eigen::MatrixXd& W,
                           std::optional<double>) const override {
    TaskOutcome out = RunTaskEpisode(pr, plant, W, TaskStart(pr, 0.0), pr.settings.T);
    if (out.diverged) {
      out.final_error = std::numeric_limits<double>::infinity();
      return out;
    }
    out.final_error = out.trajectory.back().head(2).norm();  // Ψ = p − p_T
    out.success = out.final_error <= PointMassTaskBound(pr.settings);
    return out;
  }
  nlohmann::json TaskJson(const Problem& pr, const TaskOutcome& t) const override {
    return {{"final_distance", t.final_error}, {"tolerance", PointMassTaskBound(pr.settings)}};
  }
  std::string TaskLine(const Problem& pr, const TaskOutcome& t) const override {
    return Format("%s (final distance to target %.3g, tolerance %.3g)", t.success ? "success" : "FAILED",
                  t.final_error, PointMassTaskBound(pr.settings));
  }

  JointMapping MapModel(const mjModel* m, const Settings& s) const override {
    JointMapping map = ResolveMapping(m, s.joints, s.actuators, 2, 2);
    CheckJointTypes(m, map, {mjJNT_SLIDE, mjJNT_SLIDE}, "the pointmass (two slides)");
    return map;
  }
  std::optional<PaperModelReadout> ReadPaperModel(const mjModel* m, const JointMapping& map,
                                                  const ContinuousPlant*) const override {
    if (!HasPointMassStructure(m, map)) return std::nullopt;
    const PointMassReadout r = ReadPointMass(m, map);
    PaperModelReadout out;
    out.continuous = PointMassContinuous(r.params);
    out.continuous.Bc.col(0) *= r.force_gain(0);
    out.continuous.Bc.col(1) *= r.force_gain(1);
    out.parameters = {{"mass", r.params.mass}, {"lambda_v", r.params.lambda_v}};
    out.force_gain = {r.force_gain(0), r.force_gain(1)};
    out.unmodelled = r.unmodelled.Describe();
    return out;
  }
  void ApplyReadout(const PaperModelReadout& r, Settings& s) const override {
    s.pointmass.mass = r.parameters["mass"].get<double>();
    s.pointmass.lambda_v = r.parameters["lambda_v"].get<double>();
  }
  Eigen::VectorXd Origin(const Problem& pr, const MujocoModelInfo& info) const override {
    return PlantSpec::Origin(pr, info) + pr.settings.target;  // Ψ = p − p_T
  }

  GapAxis Gap() const override {
    GapAxis g;
    g.success_rule = "final distance to the target <= 5 % of |p_T|";
    return g;
  }
  double GapQuantity(const Settings&, const Eigen::VectorXd& Omega) const override { return Omega.head(2).norm(); }
  bool GapSuccess(const Settings& s, const Eigen::VectorXd& Omega) const override {
    return Omega.head(2).norm() <= PointMassTaskBound(s);
  }
  // p1 × p2 (Ψ = p − p_T) within twice the target's distance.
  std::optional<RoaSlice> DefaultRoaSlice(const Settings& s) const override {
    const double half = 2.0 * std::max(s.target.norm(), 0.1);
    return RoaSlice{0, 1, half, half};
  }
  bool Returned(const Settings& s, const Eigen::VectorXd& Omega) const override { return GapSuccess(s, Omega); }
  std::string ReturnRule() const override { return "final distance to the target <= 5 % of |p_T|"; }
  std::pair<double, double> PlotCoordinates(const Problem& pr, const Eigen::VectorXd& Om) const override {
    return {Om(0) + pr.settings.target(0), Om(1) + pr.settings.target(1)};
  }

  PlantView View(const Problem& pr, const MujocoModelInfo& info) const override {
    const Settings& s = pr.settings;
    const std::vector<int> xy = {info.map.qpos_adr[0], info.map.qpos_adr[1]};
    PlantView v;
    v.readouts.push_back({"to target", PlantView::Readout::Kind::kTargetDistance, {}, {}, 1.0, "%.3f"});
    v.readouts.push_back({"position", PlantView::Readout::Kind::kValues, xy, {}, 1.0, "(%+.3f, %+.3f)"});
    v.readouts.push_back({"target", PlantView::Readout::Kind::kText, {}, {}, 1.0,
                          "(" + Format("%+.3f", s.target(0)) + ", " + Format("%+.3f", s.target(1)) +
                              ")  green, 5 % disc"});
    v.target = PlantView::Target{xy, {s.target(0), s.target(1)}, PointMassTaskBound(s), info.map.joints[1]};
    v.hidden_site = "target";  // the view draws the target itself
    v.framing = PlantView::Framing::kTop;
    return v;
  }
  double render_seconds() const override { return 10.0; }
  double learning_clip_seconds() const override { return 6.0; }
  std::string DescribeEpisode(const Problem& pr, const MujocoModelInfo& info, const std::vector<Eigen::VectorXd>& qpos,
                              bool) const override {
    const Eigen::VectorXd& q = qpos.back();
    const Eigen::Vector2d p(q(info.map.qpos_adr[0]), q(info.map.qpos_adr[1]));
    return "final distance to target " + Format("%.3f", (p - pr.settings.target).norm());
  }
};

}  // namespace

const PlantSpec& PointMassPlant() {
  static const PointMass spec;
  return spec;
}

}  // namespace epinet
