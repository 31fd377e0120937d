#include "epinet/plants/cartpole.h"

#include <cmath>
#include <limits>

#include "epinet/core/error.h"
#include "epinet/core/format.h"
#include "epinet/core/math.h"
#include "epinet/known_model/lqr.h"
#include "epinet/mujoco/physics.h"
#include "epinet/plants/problem.h"

namespace epinet {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The paper's continuous plant under a sign convention: θ → hinge_sign θ (its position and
// velocity rows/columns), ctrl → input_sign ctrl.
ContinuousPlant WithSigns(const ContinuousPlant& p, int hinge_sign, int input_sign) {
  Eigen::VectorXd S = Eigen::VectorXd::Ones(4);
  S(1) = S(3) = hinge_sign;
  ContinuousPlant q;
  q.Ac = S.asDiagonal() * p.Ac * S.asDiagonal();
  q.Bc = S.asDiagonal() * p.Bc * static_cast<double>(input_sign);
  return q;
}

double ParityGap(const ContinuousPlant& a, const ContinuousPlant& b) {
  return (a.Ac - b.Ac).cwiseAbs().maxCoeff() + (a.Bc - b.Bc).cwiseAbs().maxCoeff();
}

class CartPole final : public PlantSpec {
 public:
  const char* name() const override { return "cartpole"; }
  const char* description() const override { return "the paper's cart-pole balanced upright"; }
  bool open_loop_unstable() const override { return true; }
  std::optional<double> mujoco_training_theta0_max() const override { return 2.0; }

  void Resolve(const Config& c, Settings& s, const ResolveOptions& options) const override {
    const bool mujoco = s.backend == BackendKind::kMujoco;
    const bool small_signal = mujoco && s.strategy.recover_enabled();
    if (!c.Given("T")) s.T = 400;
    if (!c.Given("sigma2")) s.sigma2 = small_signal ? kMujocoSmallSignalSigma2 : 0.01;
    if (!c.Given("tol")) s.tol = mujoco ? kMujocoTol : 1e-6;
    if (!c.Given("theta0_max")) s.theta0_max_deg = small_signal ? kMujocoSmallSignalTheta0Deg : 10.0;
    if (!c.Given("W0")) s.W0 = mujoco ? InitialPolicy::kPaper : InitialPolicy::kNominal;
    if (!(s.theta0_max_deg >= 0 && s.theta0_max_deg < 180)) throw ConfigError("theta0_max must lie in [0, 180) degrees");
    const CartPoleParams& cp = s.cartpole;
    if (!(cp.M > 0 && cp.mp > 0 && cp.l > 0)) throw ConfigError("physics.M, physics.mp and physics.l must be positive");
    CheckCommonSettings(s, options, " (n = " + std::to_string(s.n) + ")");
    // With every unit lesioned no input reaches the plant: the open loop is unstable
    // (docs/method.md §4), so no admissible policy and no W* exist.
    if (s.lesion && static_cast<int>(s.lesion->units.size()) == s.n)
      throw ConfigError("lesioning all " + std::to_string(s.n) +
                        " units leaves the cart-pole with no input: it cannot be stabilised");
    s.used.insert({"theta0_max", "physics.mp", "physics.l", "physics.I", "physics.M", "physics.bf", "physics.g"});
    if (mujoco) s.used.insert({"model", "joints", "actuators", "fall_angle"});
  }
  std::string DefaultsHelp() const override {
    return "T 400, sigma2 0.01, theta0_max 10, tol 1e-6 (MuJoCo 1e-3), W0 nominal (MuJoCo paper); on MuJoCo with "
           "recovery sigma2 1e-6 and theta0_max 0.01";
  }

  void BuildModel(const Settings& s, Problem& pr) const override {
    const int ns = s.state_dim();
    pr.continuous = CartPoleContinuous(s.cartpole);
    pr.cost = CartPoleCost(s.n);
    pr.D.mean = Eigen::VectorXd::Zero(ns);
    pr.D.half_width = Eigen::VectorXd::Zero(ns);
    pr.D.half_width(1) = s.theta0_max_deg * kDeg;
  }
  bool has_nominal_W0() const override { return true; }
  std::optional<Eigen::MatrixXd> NominalW0(const Problem& pr) const override {
    return NominalCartPoleW0(pr.settings, pr.b);
  }

  double task_amplitude() const override { return kCartPoleTaskTheta0Deg; }
  Eigen::VectorXd TaskStart(const Problem& pr, double theta0_deg) const override {
    Eigen::VectorXd Omega0 = Eigen::VectorXd::Zero(pr.settings.state_dim());
    Omega0(1) = theta0_deg * kDeg;
    return Omega0;
  }
  TaskOutcome RunTaskCheck(const Problem& pr, Plant& plant, const Eigen::MatrixXd& W,
                           std::optional<double> amplitude) const override {
    TaskOutcome out = RunTaskEpisode(pr, plant, W, TaskStart(pr, amplitude.value_or(kCartPoleTaskTheta0Deg)), pr.settings.T);
    if (out.diverged) {
      out.final_error = kInf;
      out.max_abs_theta_deg = kInf;
      return out;
    }
    double max_theta = 0.0;
    for (const Eigen::VectorXd& O : out.trajectory) max_theta = std::max(max_theta, std::abs(O(1)));
    out.final_error = std::abs(out.trajectory.back()(1)) / kDeg;
    out.max_abs_theta_deg = max_theta / kDeg;
    out.success = out.max_abs_theta_deg <= kCartPoleMaxAngleDeg && out.final_error <= kCartPoleFinalAngleDeg;
    return out;
  }
  nlohmann::json TaskJson(const Problem&, const TaskOutcome& t) const override {
    return {{"theta0_deg", kCartPoleTaskTheta0Deg},
            {"final_abs_theta_deg", t.final_error},
            {"max_abs_theta_deg", t.max_abs_theta_deg}};
  }
  std::string TaskLine(const Problem&, const TaskOutcome& t) const override {
    return Format("%s (from 5 deg: max |theta| %.3g deg, final |theta| %.3g deg)", t.success ? "success" : "FAILED",
                  t.max_abs_theta_deg, t.final_error);
  }

  JointMapping MapModel(const mjModel* m, const Settings& s) const override {
    JointMapping map = ResolveMapping(m, s.joints, s.actuators, 2, 1);
    CheckJointTypes(m, map, {mjJNT_SLIDE, mjJNT_HINGE}, "the cartpole (cart: slide, pole: hinge)");
    return map;
  }
  std::optional<PaperModelReadout> ReadPaperModel(const mjModel* m, const JointMapping& map,
                                                  const ContinuousPlant* linearisation) const override {
    if (!HasCartPoleStructure(m, map)) return std::nullopt;
    const CartPoleReadout r = ReadCartPole(m, map);
    PaperModelReadout out;
    out.continuous = CartPoleContinuous(r.params);
    out.continuous.Bc *= r.force_gain;
    const CartPoleParams& p = r.params;
    out.parameters = {{"M", p.M}, {"mp", p.mp}, {"l", p.l}, {"I", p.I}, {"bf", p.bf}, {"g", p.g}};
    out.force_gain = r.force_gain;
    out.unmodelled = r.unmodelled.Describe();
    if (linearisation) {
      // The paper's θ grows as the pole tips toward +p; a hinge axis (or a gear) of the other
      // sign measures it the other way. Compare under the convention that fits.
      double best = ParityGap(*linearisation, out.continuous);
      for (int hs : {1, -1})
        for (int is : {1, -1}) {
          const double g = ParityGap(*linearisation, WithSigns(out.continuous, hs, is));
          if (g < best - 1e-12) {
            best = g;
            out.hinge_sign = hs;
            out.input_sign = is;
          }
        }
      out.continuous = WithSigns(out.continuous, out.hinge_sign, out.input_sign);
    }
    return out;
  }
  void ApplyReadout(const PaperModelReadout& r, Settings& s) const override {
    CartPoleParams& p = s.cartpole;
    p.M = r.parameters["M"].get<double>();
    p.mp = r.parameters["mp"].get<double>();
    p.l = r.parameters["l"].get<double>();
    p.I = r.parameters["I"].get<double>();
    p.bf = r.parameters["bf"].get<double>();
    p.g = r.parameters["g"].get<double>();
  }
  std::function<bool(const Eigen::VectorXd&)> Fell(const Settings& s) const override {
    const double limit = s.fall_angle_deg * kDeg;
    return [limit](const Eigen::VectorXd& Omega) { return std::abs(Omega(1)) > limit; };
  }

  GapAxis Gap() const override {
    GapAxis g;
    g.sweep = true;
    g.coordinate = 1;
    g.quantity = "theta_deg";
    g.train_ranges = {2.0, 5.0, 10.0};
    g.train_range_linear = 10.0;
    g.success_rule = "final |theta| <= 0.5 deg, |theta| never above fall_angle, no divergence";
    return g;
  }
  double GapQuantity(const Settings&, const Eigen::VectorXd& Omega) const override { return Omega(1) / kDeg; }
  bool GapSuccess(const Settings&, const Eigen::VectorXd& Omega) const override {
    return std::abs(Omega(1) / kDeg) <= kCartPoleFinalAngleDeg;
  }
  // θ × θ̇, θ within ±60 deg (θ̇'s range from the open loop's unstable mode).
  std::optional<RoaSlice> DefaultRoaSlice(const Settings&) const override { return RoaSlice{1, 3, 60.0, 0.0}; }
  bool Returned(const Settings& s, const Eigen::VectorXd& Omega) const override { return GapSuccess(s, Omega); }
  std::string ReturnRule() const override { return "final |theta| <= 0.5 deg (the gap study's rule)"; }
  std::pair<std::vector<std::string>, std::vector<std::string>> CoordinateNames(int) const override {
    return {{"p", "theta"}, {"v", "omega"}};
  }
  std::pair<double, double> PlotCoordinates(const Problem&, const Eigen::VectorXd& Om) const override {
    return {Om(0), Om(1) / kDeg};
  }

  PlantView View(const Problem&, const MujocoModelInfo& info) const override {
    PlantView v;
    v.readouts.push_back({"theta", PlantView::Readout::Kind::kValues, {info.map.qpos_adr[1]}, {}, 180.0 / M_PI, "%+.2f deg"});
    v.readouts.push_back({"cart", PlantView::Readout::Kind::kValues, {info.map.qpos_adr[0]}, {}, 1.0, "%+.3f m"});
    v.framing = PlantView::Framing::kSide;
    return v;
  }
  std::string DescribeEpisode(const Problem&, const MujocoModelInfo& info, const std::vector<Eigen::VectorXd>& qpos,
                              bool fell) const override {
    if (fell) return "the pole falls";
    double mx = 0;
    for (const Eigen::VectorXd& q : qpos) mx = std::max(mx, std::abs(q(info.map.qpos_adr[1])));
    return "max |theta| " + Format("%.2f deg", mx / kDeg);
  }
};

}  // namespace

Eigen::MatrixXd NominalCartPoleW0(const Settings& s, const Eigen::MatrixXd& b) {
  const DiscretePlant nominal = DiscretizeEuler(CartPoleContinuous(NominalCartPole(s.cartpole)), s.dt);
  const AugmentedSystem sys = Augment(nominal, b, s.dt);
  const CostWeights w = CartPoleCost(s.n);
  return DiscountedDare(sys.A, sys.B, w.Q, w.R, s.gamma).W;
}

const PlantSpec& CartPolePlant() {
  static const CartPole spec;
  return spec;
}

}  // namespace epinet
