#include "epinet/plants/mjcf.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "epinet/core/closed_loop.h"
#include "epinet/core/error.h"
#include "epinet/core/format.h"
#include "epinet/core/math.h"
#include "epinet/known_model/lqr.h"
#include "epinet/plants/mjcf_defaults.h"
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
  int task_steps(const Settings& s) const override { return task_steps_of(s); }
  double return_fraction() const override { return kMjcfTaskFinalFraction; }
  std::string DefaultModelPath() const override { return ""; }

  void Resolve(const Config& c, Settings& s, const ResolveOptions& options) const override {
    if (s.model.empty()) throw ConfigError("plant \"mjcf\" needs a model (--model FILE or config key \"model\")");
    // The model's operating point and linearisation, which the defaults and checks depend on.
    const MjModelPtr model = LoadMujocoModel(s.model);
    JointMapping map = ResolveMapping(model.get(), s.joints, s.actuators);
    const OperatingPoint op = FindEquilibrium(model.get(), StartingPoint(model.get(), s.keyframe), map.actuators);
    // Contacts make the linearisation one-sided and the pose possibly held by them: outside the
    // method (a smooth plant about an equilibrium).
    const std::vector<std::string> contacts = ContactsAt(model.get(), op);
    if (!contacts.empty())
      throw ConfigError("the operating pose (" + op.source + ") has " + std::to_string(contacts.size()) +
                        " contact(s), e.g. geoms " + contacts.front() +
                        ": contact dynamics are outside the method's smooth linear model; separate the geoms, give "
                        "them contype=\"0\" conaffinity=\"0\" or disable contacts (<flag contact=\"disable\"/>)");
    s.derived = json::object();
    map = ReachableMapping(model.get(), map, op, c.Given("joints"), s);
    s.joint_count = map.m();
    s.actuator_count = map.a();
    s.joint_is_hinge.clear();
    s.task_perturbation.clear();
    for (int j : map.joints) {
      const bool hinge = model->jnt_type[j] == mjJNT_HINGE;
      s.joint_is_hinge.push_back(hinge);
      double d = hinge ? kMjcfTaskHinge : kMjcfTaskSlide;
      if (model->jnt_limited[j]) {
        const double q = op.qpos(model->jnt_qposadr[j]);
        d = std::min(d, 0.5 * std::min(q - model->jnt_range[2 * j], model->jnt_range[2 * j + 1] - q));
      }
      s.task_perturbation.push_back(std::max(0.0, d));
    }
    s.ctrl_room.clear();
    for (int a : map.actuators)
      s.ctrl_room.push_back(model->actuator_ctrllimited[a]
                                ? std::max(0.0, std::min(op.ctrl(a) - model->actuator_ctrlrange[2 * a],
                                                         model->actuator_ctrlrange[2 * a + 1] - op.ctrl(a)))
                                : kInf);
    if (s.joint_count < 1) throw ConfigError("plant \"mjcf\": the model has no slide or hinge joint to map");
    if (!c.Given("strategy")) s.strategy.kind = Strategy::kAnneal;
    const int m = s.joint_count;
    if (!c.Given("dt")) {
      const PeriodChoice p = ChooseControlPeriod(LinearizeContinuous(model.get(), map, kLinearizeEps, &op),
                                                 model->opt.timestep);
      s.dt = p.dt;
      s.derived["dt"] = {{"value", p.dt}, {"reason", p.reason}, {"growth_per_period", p.growth}};
    }
    if (!c.Given("T")) s.T = std::max(400, s.feature_count() + s.feature_count() / 4);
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
    if (!c.Given("sigma2")) {
      // After the common checks (a valid n, gamma, ...): the run's own b (its generator's first
      // draws, as BuildProblem takes them) and the map W* refers to.
      Rng rng(s.seed);
      const Eigen::MatrixXd b = DrawReadout(map.a(), s.n, rng);
      const CostWeights cost = Cost(s);
      const ExplorationChoice e =
          ChooseExploration(LinearizeDiscrete(model.get(), map, s.dt, kLinearizeEps, &op), b, s.dt, cost.Q, cost.R,
                            s.gamma, s.initial_spread, model.get(), map, op);
      s.sigma2 = e.sigma2;
      s.derived["sigma2"] = {{"value", e.sigma2}, {"reason", e.reason}};
    }
    s.used.insert({"model", "joints", "actuators", "fall_angle", "keyframe", "cost.qpos", "cost.qvel", "cost.x",
                   "cost.u", "initial_spread"});
  }
  std::string DefaultsHelp() const override {
    return "strategy anneal, T max(400, 1.25 p), dt from the model (open-loop growth at most 1.5 per period, at most "
           "0.1), sigma2 from the model (exploration alone moves each joint by its initial_spread), tol 1e-5, W0 zero, "
           "initial_spread 1e-6 per joint, cost 10 per hinge / 1 per slide, joints no actuator reaches left out";
  }

  static CostWeights Cost(const Settings& s) {
    CostWeights cost;
    const int ns = s.state_dim();
    cost.Q = Eigen::MatrixXd::Zero(ns, ns);
    cost.Q.diagonal() << Vec(s.cost_qpos), Vec(s.cost_qvel), Vec(s.cost_x);
    cost.R = Vec(s.cost_u).asDiagonal();
    return cost;
  }

  // The mapping without the joints no mapped actuator reaches (uncontrollable modes of the
  // linearisation at the operating point): left out of the state by default when they separate
  // exactly, else refused, naming the joints.
  static JointMapping ReachableMapping(const mjModel* model, const JointMapping& map, const OperatingPoint& op,
                                       bool joints_given, Settings& s) {
    const ReachCheck rc = CheckReachable(LinearizeContinuous(model, map, kLinearizeEps, &op));
    if (rc.ok()) return map;
    std::set<int> involved;
    std::string modes;
    for (const UncontrollableMode& mode : rc.modes) {
      involved.insert(mode.joints.begin(), mode.joints.end());
      modes += (modes.empty() ? "" : ", ") + (mode.lambda.imag() == 0 ? Format("%.4g", mode.lambda.real())
                                                                      : Format("%.4g%+.4gi", mode.lambda.real(),
                                                                               mode.lambda.imag()));
    }
    std::string names;
    for (int i : involved) names += (names.empty() ? "" : ", ") + ("\"" + map.joint_names[i] + "\"");
    const std::string what = "the mapped actuators cannot reach joint(s) " + names +
                             " (uncontrollable modes of the linearisation at the operating point, lambda = " + modes +
                             " 1/s; PBH test)";
    if (joints_given || rc.separable.empty())
      throw ConfigError(what + (joints_given ? "; leave them out of --joints" : "; map the joints to learn with --joints") +
                        " or add an actuator that reaches them");
    std::vector<std::string> kept, left;
    for (int i = 0; i < map.m(); ++i)
      (std::count(rc.separable.begin(), rc.separable.end(), i) ? left : kept).push_back(map.joint_names[i]);
    s.joints = kept;
    s.derived["joints"] = {{"value", kept}, {"left_out", left}, {"reason", what + ": left out of the state"}};
    return ResolveMapping(model, s.joints, s.actuators);
  }

  void BuildModel(const Settings& s, Problem& pr) const override {
    // Placeholders until the backend linearises the model about its operating point.
    const int m = s.m(), ns = s.state_dim();
    pr.continuous.Ac = Eigen::MatrixXd::Zero(2 * m, 2 * m);
    pr.continuous.Bc = Eigen::MatrixXd::Zero(2 * m, s.actuator_count);
    pr.cost = Cost(s);
    pr.D.mean = Eigen::VectorXd::Zero(ns);
    pr.D.half_width = Eigen::VectorXd::Zero(ns);
    pr.D.half_width.head(m) = Vec(s.initial_spread);
  }

  // Ψ0 = the task's perturbation of every mapped joint, the rest 0.
  Eigen::VectorXd TaskStart(const Problem& pr, double) const override {
    Eigen::VectorXd Omega0 = Eigen::VectorXd::Zero(pr.settings.state_dim());
    Omega0.head(pr.settings.m()) = Vec(pr.settings.task_perturbation);
    return Omega0;
  }
  TaskOutcome RunTaskCheck(const Problem& pr, Plant& plant, const Eigen::MatrixXd& W,
                           std::optional<double>) const override {
    const Settings& s = pr.settings;
    const int m = s.m();
    Eigen::VectorXd scale = Eigen::VectorXd::Zero(m);
    for (int i = 0; i < m; ++i)
      if (s.task_perturbation[i] > 0) scale(i) = 1.0 / s.task_perturbation[i];
    auto error = [&](const Eigen::VectorXd& O) { return O.head(m).cwiseProduct(scale).norm(); };
    const Eigen::VectorXd Omega0 = TaskStart(pr, 0.0) * PerturbationFit(pr, TaskStart(pr, 0.0));
    const long limits0 = plant.limit_counts().ctrl_clamped + plant.limit_counts().joint_limit;
    TaskOutcome out = RunTaskEpisode(pr, plant, W, Omega0, task_steps(s));
    double max_hinge = 0.0;
    for (const Eigen::VectorXd& O : out.trajectory)
      for (int i = 0; i < m; ++i)
        if (s.joint_is_hinge[i]) max_hinge = std::max(max_hinge, std::abs(O(i)));
    out.limit_steps = plant.limit_counts().ctrl_clamped + plant.limit_counts().joint_limit - limits0;
    out.max_abs_theta_deg = out.diverged ? kInf : max_hinge / kDeg;
    out.fell = out.max_abs_theta_deg > s.fall_angle_deg;
    out.final_error = out.diverged || !(error(Omega0) > 0) ? kInf : error(out.trajectory.back()) / error(Omega0);
    out.success = !out.diverged && !out.fell && out.final_error <= kMjcfTaskFinalFraction;
    return out;
  }
  // The factor (≤ 1) that keeps, along the noise-free closed loop of W* on the reference map from
  // Omega0, every limited control within kMjcfTaskCtrlShare of its room to the ctrlrange and
  // every mapped joint within kMjcfTaskPeakHinge / kMjcfTaskPeakSlide of the operating point: the
  // perturbation the actuators can reject by the linearisation while it stays small-signal.
  static double PerturbationFit(const Problem& pr, const Eigen::VectorXd& Omega0) {
    const Settings& s = pr.settings;
    const AugmentedSystem sys = pr.ReferenceSystem();
    Eigen::MatrixXd Acl;
    try {
      Acl = sys.A + sys.B * DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, s.gamma).W;
    } catch (const std::exception&) {
      return 1.0;  // no optimum: the check runs at full size
    }
    Eigen::VectorXd Omega = Omega0;
    double peak = 0.0;
    for (int t = 0; t < task_steps_of(s); ++t) {
      Omega = Acl * Omega;
      const Eigen::VectorXd ctrl = pr.b * Omega.tail(s.n);
      for (int j = 0; j < ctrl.size(); ++j)
        if (std::isfinite(s.ctrl_room[j])) peak = std::max(peak, std::abs(ctrl(j)) / (kMjcfTaskCtrlShare * s.ctrl_room[j]));
      for (int i = 0; i < s.m(); ++i)
        peak = std::max(peak, std::abs(Omega(i)) / (s.joint_is_hinge[i] ? kMjcfTaskPeakHinge : kMjcfTaskPeakSlide));
    }
    return peak > 1.0 ? 1.0 / peak : 1.0;
  }
  static int task_steps_of(const Settings& s) { return std::max(s.T, kMjcfTaskSteps); }

  nlohmann::json TaskJson(const Problem& pr, const TaskOutcome& t) const override {
    const Settings& s = pr.settings;
    const std::vector<double> used = Perturbation(s, t);
    const double full = Vec(s.task_perturbation).norm();
    return {{"perturbation", used},
            {"perturbation_full_size", s.task_perturbation},
            {"perturbation_scale", full > 0 ? Vec(used).norm() / full : 1.0},
            {"perturbation_rule", Format("every mapped joint at once: %g deg per hinge, %g m per slide, at most half "
                                         "the way to a limited joint's range end, scaled down where W* on the "
                                         "linearisation would need more than half a limited actuator's room in "
                                         "ctrlrange or swing a hinge beyond 10 deg or a slide beyond 1 m",
                                         kMjcfTaskHinge / kDeg, kMjcfTaskSlide)},
            {"final_rel_error", t.final_error},
            {"tolerance", kMjcfTaskFinalFraction},
            {"max_abs_hinge_deg", t.max_abs_theta_deg},
            {"fall_angle_deg", s.fall_angle_deg},
            {"fell", t.fell},
            {"limit_steps", t.limit_steps}};
  }
  // The perturbation the task episode started from (its first state's Ψ).
  static std::vector<double> Perturbation(const Settings& s, const TaskOutcome& t) {
    std::vector<double> d(static_cast<size_t>(s.m()), 0.0);
    if (!t.trajectory.empty())
      for (int i = 0; i < s.m(); ++i) d[i] = t.trajectory.front()(i);
    return d;
  }
  std::string TaskLine(const Problem& pr, const TaskOutcome& t) const override {
    const std::vector<double> d = Perturbation(pr.settings, t);
    double hinge = 0.0, slide = 0.0;
    for (int i = 0; i < pr.settings.m(); ++i) {
      double& largest = pr.settings.joint_is_hinge[i] ? hinge : slide;
      largest = std::max(largest, std::abs(d[i]));
    }
    std::string from;
    if (hinge > 0) from += Format("%.3g deg per hinge", hinge / kDeg);
    if (slide > 0) from += (from.empty() ? "" : ", ") + Format("%.3g m per slide", slide);
    return Format("%s (from a perturbation of %s: final error %.3g of the initial, tolerance %.3g; max |hinge| %.3g "
                  "deg; %ld steps at a limit%s)",
                  t.success ? "success" : "FAILED", from.c_str(), t.final_error, kMjcfTaskFinalFraction,
                  t.max_abs_theta_deg, t.limit_steps, t.fell ? "; fell" : "");
  }

  JointMapping MapModel(const mjModel* m, const Settings& s) const override {
    JointMapping map = ResolveMapping(m, s.joints, s.actuators);
    if (map.m() != s.m() || map.a() != s.actuator_count)
      throw ConfigError("the settings were resolved for another mapping of " + s.model);
    return map;
  }
  OperatingPoint OperatingPointOf(const mjModel* m, const Settings& s) const override {
    return FindEquilibrium(m, StartingPoint(m, s.keyframe), MapModel(m, s).actuators);
  }
  // The operating point, the joints left out and the reference map (the derived defaults are the
  // settings', result.json's "derived": problem.json stays the same when config.json is fed back).
  void PrepareMujoco(Problem& pr, const MujocoModelInfo& info, nlohmann::json& backend) const override {
    const mjModel* m = info.model;
    backend["operating_point"] = OperatingPointJson(info.op);
    std::vector<std::string> unmapped;
    for (int j = 0; j < m->njnt; ++j)
      if (std::find(info.map.joints.begin(), info.map.joints.end(), j) == info.map.joints.end())
        unmapped.push_back(MujocoName(m, mjOBJ_JOINT, j));
    backend["unmapped_joints"] = unmapped;
    pr.continuous = info.lin.continuous;
    // One reference model: the "paper" map of a generic model is the map MuJoCo steps (the one W*
    // refers to, and linearize's first row); forward Euler is only reported.
    pr.paper = info.lin.mujoco;
    backend["rho_A_d_euler"] = SpectralRadius(info.lin.euler.Ad);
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
    // The task check's start (every mapped joint at its perturbation) scaled to where its largest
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
