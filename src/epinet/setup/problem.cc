#include "epinet/setup/problem.h"

#include "epinet/core/math.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "epinet/models/linear_plant.h"
#include "epinet/known_model/lqr.h"

namespace epinet {

AugmentedSystem Problem::PaperSystem(const std::vector<int>& lesion) const {
  return Augment(paper, b, settings.dt, lesion);
}

AugmentedSystem Problem::ReferenceSystem(const std::vector<int>& lesion) const {
  return Augment(reference, b, settings.dt, lesion);
}

Eigen::MatrixXd NominalCartPoleW0(const Settings& s, const Eigen::MatrixXd& b) {
  const DiscretePlant nominal = DiscretizeEuler(CartPoleContinuous(NominalCartPole(s.cartpole)), s.dt);
  const AugmentedSystem sys = Augment(nominal, b, s.dt);
  const CostWeights w = CartPoleCost(s.n);
  return DiscountedDare(sys.A, sys.B, w.Q, w.R, s.gamma).W;
}

Problem BuildProblem(const Settings& s, Rng& rng) {
  Problem pr;
  pr.settings = s;
  pr.n = s.n;
  const int ns = s.state_dim();
  pr.m = s.m();
  if (s.plant == PlantKind::kMjcf) {
    // Placeholders until the backend linearises the model about its operating point.
    const int m = s.m();
    pr.continuous.Ac = Eigen::MatrixXd::Zero(2 * m, 2 * m);
    pr.continuous.Bc = Eigen::MatrixXd::Zero(2 * m, s.actuator_count);
    pr.cost.Q = Eigen::MatrixXd::Zero(ns, ns);
    pr.cost.Q.diagonal() << s.cost_qpos, s.cost_qvel, s.cost_x;
    pr.cost.R = s.cost_u.asDiagonal();
    pr.D.mean = Eigen::VectorXd::Zero(ns);
    pr.D.half_width = Eigen::VectorXd::Zero(ns);
    pr.D.half_width.head(m) = s.initial_spread;
  } else if (s.plant == PlantKind::kPointMass) {
    pr.continuous = PointMassContinuous(s.pointmass);
    pr.cost = PointMassCost(s.n);
    pr.D.mean = Eigen::VectorXd::Zero(ns);
    pr.D.mean.head(2) = -s.target;
    pr.D.half_width = Eigen::VectorXd::Zero(ns);
  } else {
    pr.continuous = CartPoleContinuous(s.cartpole);
    pr.cost = CartPoleCost(s.n);
    pr.D.mean = Eigen::VectorXd::Zero(ns);
    pr.D.half_width = Eigen::VectorXd::Zero(ns);
    pr.D.half_width(1) = s.theta0_max_deg * kDeg;
  }
  const int a = pr.continuous.a();
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  pr.b.resize(a, s.n);
  for (int i = 0; i < a; ++i)
    for (int j = 0; j < s.n; ++j) pr.b(i, j) = unit(rng);
  pr.paper = DiscretizeEuler(pr.continuous, s.dt);
  pr.reference = pr.paper;
  if (s.plant != PlantKind::kMjcf) BuildInitialPolicy(pr);  // mjcf: the backend builds it
  return pr;
}

void BuildInitialPolicy(Problem& pr) {
  const Settings& s = pr.settings;
  const int ns = s.state_dim();
  try {
    if (s.W0 == InitialPolicy::kZero) {
      pr.W0 = Eigen::MatrixXd::Zero(s.n, ns);
    } else if (s.W0 == InitialPolicy::kNominal) {
      pr.W0 = NominalCartPoleW0(s, pr.b);
    } else if (s.W0 == InitialPolicy::kPaper) {
      const AugmentedSystem sys = pr.PaperSystem();
      pr.W0 = DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, s.gamma).W;
    } else {
      pr.W0 = s.W0_matrix;
    }
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("cannot build W0 \"") + ToString(s.W0) + "\": " + e.what());
  }
}

Eigen::VectorXd TaskInitialState(const Problem& pr, double theta0_deg) {
  Eigen::VectorXd Omega0 = Eigen::VectorXd::Zero(pr.settings.state_dim());
  if (pr.settings.plant == PlantKind::kMjcf)
    Omega0.head(pr.settings.m()) = pr.settings.initial_spread;
  else if (pr.settings.plant == PlantKind::kPointMass)
    Omega0.head(2) = -pr.settings.target;
  else
    Omega0(1) = theta0_deg * kDeg;
  return Omega0;
}

namespace {

// The generic MJCF plant's task (docs/method.md §9).
TaskOutcome RunMjcfTaskCheck(const Problem& pr, Plant& plant, const Eigen::MatrixXd& W) {
  const Settings& s = pr.settings;
  const int m = s.m();
  TaskOutcome out;
  Eigen::VectorXd Omega = TaskInitialState(pr);
  Eigen::VectorXd scale = Eigen::VectorXd::Zero(m);
  for (int i = 0; i < m; ++i)
    if (s.initial_spread(i) > 0) scale(i) = 1.0 / s.initial_spread(i);
  auto error = [&](const Eigen::VectorXd& O) { return O.head(m).cwiseProduct(scale).norm(); };
  auto max_hinge = [&](const Eigen::VectorXd& O) {
    double a = 0.0;
    for (int i = 0; i < m; ++i)
      if (s.joint_is_hinge[i]) a = std::max(a, std::abs(O(i)));
    return a;
  };
  plant.Reset(Omega);
  const long limits0 = plant.limit_counts().ctrl_clamped + plant.limit_counts().joint_limit;
  const double e0 = error(Omega);
  out.trajectory.push_back(Omega);
  double max_theta = max_hinge(Omega);
  Eigen::VectorXd u;
  const int steps = std::max(s.T, kMjcfTaskSteps);
  for (int t = 0; t < steps; ++t) {
    u = W * Omega;
    out.cost += Omega.dot(pr.cost.Q * Omega) + u.dot(pr.cost.R * u);
    Omega = plant.Step(u);
    if (!Omega.allFinite() || Omega.norm() > s.divergence_bound) {
      out.diverged = true;
      break;
    }
    out.trajectory.push_back(Omega);
    max_theta = std::max(max_theta, max_hinge(Omega));
  }
  out.limit_steps = plant.limit_counts().ctrl_clamped + plant.limit_counts().joint_limit - limits0;
  out.max_abs_theta_deg = out.diverged ? std::numeric_limits<double>::infinity() : max_theta / kDeg;
  out.fell = out.max_abs_theta_deg > s.fall_angle_deg;
  out.final_error = out.diverged ? std::numeric_limits<double>::infinity() : error(Omega) / e0;
  out.success = !out.diverged && !out.fell && out.limit_steps == 0 && out.final_error <= kMjcfTaskFinalFraction;
  return out;
}

}  // namespace

TaskOutcome RunTaskCheck(const Problem& pr, Plant& plant, const Eigen::MatrixXd& W, double theta0_deg) {
  if (pr.settings.plant == PlantKind::kMjcf) return RunMjcfTaskCheck(pr, plant, W);
  TaskOutcome out;
  Eigen::VectorXd Omega = TaskInitialState(pr, theta0_deg);
  plant.Reset(Omega);
  out.trajectory.reserve(pr.settings.T + 1);
  out.trajectory.push_back(Omega);
  const bool cart = pr.settings.plant == PlantKind::kCartPole;
  double max_theta = cart ? std::abs(Omega(1)) : 0.0;
  Eigen::VectorXd u;
  for (int t = 0; t < pr.settings.T; ++t) {
    u = W * Omega;
    out.cost += Omega.dot(pr.cost.Q * Omega) + u.dot(pr.cost.R * u);
    Omega = plant.Step(u);
    if (!Omega.allFinite() || Omega.norm() > pr.settings.divergence_bound) {
      out.diverged = true;
      break;
    }
    out.trajectory.push_back(Omega);
    if (cart) max_theta = std::max(max_theta, std::abs(Omega(1)));
  }
  if (out.diverged) {
    out.success = false;
    out.final_error = std::numeric_limits<double>::infinity();
    out.max_abs_theta_deg = cart ? std::numeric_limits<double>::infinity() : 0.0;
    return out;
  }
  if (cart) {
    out.final_error = std::abs(Omega(1)) / kDeg;
    out.max_abs_theta_deg = max_theta / kDeg;
    out.success = out.max_abs_theta_deg <= kCartPoleMaxAngleDeg && out.final_error <= kCartPoleFinalAngleDeg;
  } else {
    out.final_error = Omega.head(2).norm();  // Ψ = p − p_T
    out.success = out.final_error <= PointMassTaskBound(pr.settings);
  }
  return out;
}

std::unique_ptr<Plant> MakeLinearPlant(const Problem& pr) {
  return std::make_unique<LinearPlant>(pr.paper, pr.b, pr.settings.dt);
}

}  // namespace epinet
