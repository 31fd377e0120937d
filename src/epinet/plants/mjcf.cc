#include "epinet/plants/mjcf.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "epinet/core/closed_loop.h"
#include "epinet/core/error.h"
#include "epinet/core/format.h"
#include "epinet/core/math.h"
#include "epinet/known_model/lqr.h"
#include "epinet/plants/problem.h"

namespace epinet {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Default start of a rendered policy episode: the task's start scaled to these amplitudes.
constexpr double kRenderHinge = 1.0 * kDeg;  // rad
constexpr double kRenderSlide = 0.01;        // m

Eigen::VectorXd Vec(const std::vector<double>& v) { return Eigen::Map<const Eigen::VectorXd>(v.data(), v.size()); }

class Mjcf final : public PlantSpec {
 public:
  const char* name() const override { return "mjcf"; }
  const char* description() const override {
    return "any MJCF model's slide/hinge joints about an operating point (MuJoCo only)";
  }
  bool paper_plant() const override { return false; }
  bool takes_any_model() const override { return true; }
  bool has_linear_model() const override { return false; }
  bool builds_W0_with_problem() const override { return false; }
  bool holds_operating_point() const override { return true; }
  bool reports_limits() const override { return true; }
  int task_steps(const Settings& s) const override { return std::max(s.T, kMjcfTaskSteps); }
  double return_fraction() const override { return kMjcfTaskFinalFraction; }
  std::string DefaultModelPath() const override { return ""; }

  void Resolve(const Config& c, Settings& s, const ResolveOptions& options) const override {
    if (s.model.empty()) throw ConfigError("plant \"mjcf\" needs a model (--model FILE or config key \"model\")");
    {
      // The mapping's size and joint types, which the defaults and checks depend on.
      const MjModelPtr model = LoadMujocoModel(s.model);
      const JointMapping map = ResolveMapping(model.get(), s.joints, s.actuators);
      s.joint_count = map.m();
      s.actuator_count = map.a();
      s.joint_is_hinge.clear();
      for (int j : map.joints) s.joint_is_hinge.push_back(model->jnt_type[j] == mjJNT_HINGE);
    }
    if (s.joint_count < 1) throw ConfigError("plant \"mjcf\": the model has no slide or hinge joint to map");
    if (!c.Given("strategy")) s.strategy.kind = Strategy::kAnneal;
    const int m = s.joint_count;
    if (!c.Given("T")) s.T = std::max(400, s.feature_count() + s.feature_count() / 4);
    if (!c.Given("sigma2")) s.sigma2 = kMjcfSigma2;
    if (!c.Given("tol")) s.tol = kMjcfTol;
    s.theta0_max_deg = 0.0;
    if (!c.Given("W0")) s.W0 = InitialPolicy::kZero;
    Eigen::VectorXd pose_w(m), spread(m);
    for (int i = 0; i < m; ++i) {
      pose_w(i) = s.joint_is_hinge[i] ? kMjcfHingeWeight : kMjcfSlideWeight;
      spread(i) = s.joint_is_hinge[i] ? kMjcfHingeSpread : kMjcfSlideSpread;
    }
    const Eigen::VectorXd unit_w = Eigen::VectorXd::Constant(s.n, kMjcfNetworkWeight);
    s.cost_qpos = ExpandWeights(s.cost_qpos, pose_w, "cost.qpos", "one per mapped joint");
    s.cost_qvel = ExpandWeights(s.cost_qvel, pose_w, "cost.qvel", "one per mapped joint");
    s.cost_x = ExpandWeights(s.cost_x, unit_w, "cost.x", "one per unit");
    s.cost_u = ExpandWeights(s.cost_u, unit_w, "cost.u", "one per unit");
    s.initial_spread = ExpandWeights(s.initial_spread, spread, "initial_spread", "one per mapped joint");
    if (!(*std::min_element(s.cost_u.begin(), s.cost_u.end()) > 0))
      throw ConfigError("config key \"cost.u\" must be positive (R must be positive definite)");
    if (!(*std::max_element(s.initial_spread.begin(), s.initial_spread.end()) > 0))
      throw ConfigError("config key \"initial_spread\" must have a positive entry");
    CheckCommonSettings(s, options, " (n = " + std::to_string(s.n) + ", m = " + std::to_string(m) + ")");
    s.used.insert({"model", "joints", "actuators", "fall_angle", "keyframe", "cost.qpos", "cost.qvel", "cost.x",
                   "cost.u", "initial_spread"});
  }
  std::string DefaultsHelp() const override {
    return "strategy anneal, T max(400, 1.25 p), sigma2 1e-10, tol 1e-5, W0 zero, initial_spread 1e-6 per joint, "
           "cost 10 per hinge / 1 per slide";
  }

  void BuildModel(const Settings& s, Problem& pr) const override {
    // Placeholders until the backend linearises the model about its operating point.
    const int m = s.m(), ns = s.state_dim();
    pr.continuous.Ac = Eigen::MatrixXd::Zero(2 * m, 2 * m);
    pr.continuous.Bc = Eigen::MatrixXd::Zero(2 * m, s.actuator_count);
    pr.cost.Q = Eigen::MatrixXd::Zero(ns, ns);
    pr.cost.Q.diagonal() << Vec(s.cost_qpos), Vec(s.cost_qvel), Vec(s.cost_x);
    pr.cost.R = Vec(s.cost_u).asDiagonal();
    pr.D.mean = Eigen::VectorXd::Zero(ns);
    pr.D.half_width = Eigen::VectorXd::Zero(ns);
    pr.D.half_width.head(m) = Vec(s.initial_spread);
  }

  // Ψ0 = the initial spread of every mapped joint (the corner of D), the rest 0.
  Eigen::VectorXd TaskStart(const Problem& pr, double) const override {
    Eigen::VectorXd Omega0 = Eigen::VectorXd::Zero(pr.settings.state_dim());
    Omega0.head(pr.settings.m()) = Vec(pr.settings.initial_spread);
    return Omega0;
  }
  TaskOutcome RunTaskCheck(const Problem& pr, Plant& plant, const Eigen::MatrixXd& W,
                           std::optional<double>) const override {
    const Settings& s = pr.settings;
    const int m = s.m();
    Eigen::VectorXd scale = Eigen::VectorXd::Zero(m);
    for (int i = 0; i < m; ++i)
      if (s.initial_spread[i] > 0) scale(i) = 1.0 / s.initial_spread[i];
    auto error = [&](const Eigen::VectorXd& O) { return O.head(m).cwiseProduct(scale).norm(); };
    const Eigen::VectorXd Omega0 = TaskStart(pr, 0.0);
    const long limits0 = plant.limit_counts().ctrl_clamped + plant.limit_counts().joint_limit;
    TaskOutcome out = RunTaskEpisode(pr, plant, W, Omega0, task_steps(s));
    double max_hinge = 0.0;
    for (const Eigen::VectorXd& O : out.trajectory)
      for (int i = 0; i < m; ++i)
        if (s.joint_is_hinge[i]) max_hinge = std::max(max_hinge, std::abs(O(i)));
    out.limit_steps = plant.limit_counts().ctrl_clamped + plant.limit_counts().joint_limit - limits0;
    out.max_abs_theta_deg = out.diverged ? kInf : max_hinge / kDeg;
    out.fell = out.max_abs_theta_deg > s.fall_angle_deg;
    out.final_error = out.diverged ? kInf : error(out.trajectory.back()) / error(Omega0);
    out.success = !out.diverged && !out.fell && out.limit_steps == 0 && out.final_error <= kMjcfTaskFinalFraction;
    return out;
  }
  nlohmann::json TaskJson(const Problem& pr, const TaskOutcome& t) const override {
    const Settings& s = pr.settings;
    return {{"initial_pose_offset", s.initial_spread},
            {"final_rel_error", t.final_error},
            {"tolerance", kMjcfTaskFinalFraction},
            {"max_abs_hinge_deg", t.max_abs_theta_deg},
            {"fall_angle_deg", s.fall_angle_deg},
            {"fell", t.fell},
            {"limit_steps", t.limit_steps}};
  }
  std::string TaskLine(const Problem&, const TaskOutcome& t) const override {
    return Format("%s (from the initial spread: final error %.3g of the initial, tolerance %.3g; max |hinge| %.3g deg; "
                  "%ld steps at a limit%s)",
                  t.success ? "success" : "FAILED", t.final_error, kMjcfTaskFinalFraction, t.max_abs_theta_deg,
                  t.limit_steps, t.fell ? "; fell" : "");
  }

  JointMapping MapModel(const mjModel* m, const Settings& s) const override {
    JointMapping map = ResolveMapping(m, s.joints, s.actuators);
    if (map.m() != s.m() || map.a() != s.actuator_count)
      throw ConfigError("the settings were resolved for another mapping of " + s.model);
    return map;
  }
  OperatingPoint OperatingPointOf(const mjModel* m, const Settings& s) const override {
    return FindEquilibrium(m, StartingPoint(m, s.keyframe));
  }
  // Its "paper" model is forward Euler of the model's own linearisation at the operating point.
  void PrepareMujoco(Problem& pr, const MujocoModelInfo& info, nlohmann::json& backend) const override {
    const mjModel* m = info.model;
    backend["operating_point"] = OperatingPointJson(info.op);
    std::vector<std::string> unmapped;
    for (int j = 0; j < m->njnt; ++j)
      if (std::find(info.map.joints.begin(), info.map.joints.end(), j) == info.map.joints.end())
        unmapped.push_back(MujocoName(m, mjOBJ_JOINT, j));
    backend["unmapped_joints"] = unmapped;
    pr.continuous = info.lin.continuous;
    pr.paper = info.lin.euler;
    backend["rho_A_d_euler"] = SpectralRadius(pr.paper.Ad);
  }
  Eigen::VectorXd Origin(const Problem&, const MujocoModelInfo& info) const override {
    Eigen::VectorXd origin(info.map.m());
    for (int i = 0; i < info.map.m(); ++i) origin(i) = info.op.qpos(info.map.qpos_adr[i]);
    return origin;
  }
  // Any mapped hinge past fall_angle.
  std::function<bool(const Eigen::VectorXd&)> Fell(const Settings& s) const override {
    std::vector<int> hinges;
    for (int i = 0; i < s.m(); ++i)
      if (s.joint_is_hinge[i]) hinges.push_back(i);
    if (hinges.empty()) return {};
    const double limit = s.fall_angle_deg * kDeg;
    return [limit, hinges](const Eigen::VectorXd& Omega) {
      for (int i : hinges)
        if (std::abs(Omega(i)) > limit) return true;
      return false;
    };
  }

  // Each mapped joint's deviation from the operating pose.
  PlantView View(const Problem& pr, const MujocoModelInfo& info) const override {
    const Settings& s = pr.settings;
    PlantView v;
    for (int j = 0; j < info.map.m(); ++j) {
      const int adr = info.map.qpos_adr[j];
      const bool hinge = s.joint_is_hinge[j];
      v.readouts.push_back({info.map.joint_names[j], PlantView::Readout::Kind::kValues, {adr}, {info.op.qpos(adr)},
                            hinge ? 180.0 / M_PI : 1.0, hinge ? "%+.3f deg" : "%+.4f m"});
    }
    v.framing = PlantView::Framing::kAuto;
    v.min_half_extent = 0.0;
    v.light_and_show_unseen = true;
    return v;
  }
  std::string DescribeEpisode(const Problem&, const MujocoModelInfo& info, const std::vector<Eigen::VectorXd>& qpos,
                              bool) const override {
    // The largest deviation of a mapped joint from its operating pose.
    auto deviation = [&](const Eigen::VectorXd& q) {
      double d = 0.0;
      for (int j = 0; j < info.map.m(); ++j) {
        const int adr = info.map.qpos_adr[j];
        d = std::max(d, std::abs(q(adr) - info.op.qpos(adr)));
      }
      return d;
    };
    double mx = 0;
    for (const Eigen::VectorXd& q : qpos) mx = std::max(mx, deviation(q));
    return "max deviation " + Format("%.3g", mx) + ", final " + Format("%.2g", deviation(qpos.back()));
  }
  std::optional<Eigen::VectorXd> RenderStart(const Problem& pr, const MujocoModelInfo& info, Plant& plant,
                                             const Eigen::MatrixXd& W, int steps,
                                             std::optional<double> amplitude) const override {
    const Settings& s = pr.settings;
    const int m = info.map.m();
    Eigen::VectorXd Omega0 = TaskStart(pr, 0.0);
    if (amplitude) {
      // The first mapped hinge at that angle (else the first slide at 5 cm).
      Omega0.setZero();
      int first = -1;
      for (int i = 0; i < m && first < 0; ++i)
        if (s.joint_is_hinge[i]) first = i;
      if (first >= 0) Omega0(first) = *amplitude * kDeg;
      else Omega0(0) = 0.05;
      return Omega0;
    }
    // The task check's start (every mapped joint at +initial_spread) scaled up until its largest
    // hinge is at 1° or its largest slide at 1 cm: visible, and still where the linearisation the
    // policy was learned on holds.
    double scale = kInf;
    for (int i = 0; i < m; ++i) {
      const double a = std::abs(Omega0(i));
      if (a > 0) scale = std::min(scale, (s.joint_is_hinge[i] ? kRenderHinge : kRenderSlide) / a);
    }
    if (std::isfinite(scale)) Omega0.head(m) *= scale;
    // Shrink it by 4 at a time (at most 6 times) while the noise-free closed loop from it clamps a
    // control or meets a joint limit within the episode: tight ctrlranges (dm_control's acrobot)
    // end the small-signal region sooner.
    ClosedLoopOptions o;
    o.steps = steps;
    for (int tries = 0; tries < 6; ++tries) {
      const LimitCounts before = plant.limit_counts();
      const ClosedLoopResult r = RunClosedLoop(plant, W, Omega0, o);
      const LimitCounts after = plant.limit_counts();
      if (!r.diverged && after.ctrl_clamped == before.ctrl_clamped && after.joint_limit == before.joint_limit) break;
      Omega0 *= 0.25;
    }
    return Omega0;
  }
};

}  // namespace

const PlantSpec& MjcfPlant() {
  static const Mjcf spec;
  return spec;
}

}  // namespace epinet
