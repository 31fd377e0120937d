#include "epinet/plants/mjcf_defaults.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <set>

#include "epinet/core/error.h"
#include "epinet/core/format.h"
#include "epinet/known_model/lqr.h"

namespace epinet {
namespace {

using CMatrix = Eigen::MatrixXcd;

double Scale(const ContinuousPlant& lin) {
  const double a = lin.Ac.size() ? lin.Ac.cwiseAbs().maxCoeff() : 0.0;
  const double b = lin.Bc.size() ? lin.Bc.cwiseAbs().maxCoeff() : 0.0;
  return std::max({1.0, a, b});
}

ContinuousPlant Restrict(const ContinuousPlant& lin, const std::vector<int>& joints) {
  const int m = lin.m(), k = static_cast<int>(joints.size());
  std::vector<int> idx;
  for (int j : joints) idx.push_back(j);
  for (int j : joints) idx.push_back(m + j);
  ContinuousPlant r;
  r.Ac.resize(2 * k, 2 * k);
  r.Bc.resize(2 * k, lin.a());
  for (int i = 0; i < 2 * k; ++i) {
    r.Bc.row(i) = lin.Bc.row(idx[i]);
    for (int j = 0; j < 2 * k; ++j) r.Ac(i, j) = lin.Ac(idx[i], idx[j]);
  }
  return r;
}

}  // namespace

ReachCheck CheckReachable(const ContinuousPlant& lin) {
  ReachCheck out;
  const int m = lin.m(), ns = 2 * m, a = lin.a();
  if (ns == 0) return out;
  const double tol = kPbhTol * Scale(lin);
  const Eigen::VectorXcd lambdas = Eigen::EigenSolver<Eigen::MatrixXd>(lin.Ac, false).eigenvalues();
  std::vector<std::complex<double>> seen;
  for (int e = 0; e < lambdas.size(); ++e) {
    const std::complex<double> lambda = lambdas(e);
    bool repeat = false;
    for (const auto& l : seen) repeat = repeat || std::abs(l - lambda) <= tol;
    if (repeat) continue;
    seen.push_back(lambda);
    CMatrix M(ns, ns + a);
    M.leftCols(ns) = lin.Ac.cast<std::complex<double>>() - lambda * CMatrix::Identity(ns, ns);
    M.rightCols(a) = lin.Bc.cast<std::complex<double>>();
    const Eigen::JacobiSVD<CMatrix> svd(M, Eigen::ComputeFullU);
    const Eigen::VectorXd& sv = svd.singularValues();  // ns values, descending
    std::set<int> joints;
    bool uncontrollable = false;
    for (int k = 0; k < ns; ++k) {
      if (sv(k) > tol) continue;
      uncontrollable = true;
      const Eigen::VectorXcd w = svd.matrixU().col(k);
      for (int i = 0; i < m; ++i)
        if (std::abs(w(i)) > kPbhTol * w.norm() || std::abs(w(m + i)) > kPbhTol * w.norm()) joints.insert(i);
    }
    if (uncontrollable) out.modes.push_back({lambda, std::vector<int>(joints.begin(), joints.end())});
  }
  if (out.modes.empty()) return out;
  std::set<int> U;
  for (const UncontrollableMode& mode : out.modes) U.insert(mode.joints.begin(), mode.joints.end());
  std::vector<int> keep;
  for (int i = 0; i < m; ++i)
    if (!U.count(i)) keep.push_back(i);
  if (keep.empty()) return out;
  // Nothing of the kept coordinates or the input drives the ones that leave: started at the
  // operating point they stay there (to first order), whatever the policy does.
  for (int u : U)
    for (int row : {u, m + u}) {
      if (lin.Bc.row(row).cwiseAbs().maxCoeff() > tol) return out;
      for (int k : keep)
        if (std::abs(lin.Ac(row, k)) > tol || std::abs(lin.Ac(row, m + k)) > tol) return out;
    }
  if (!CheckReachable(Restrict(lin, keep)).ok()) return out;
  out.separable.assign(U.begin(), U.end());
  return out;
}

PeriodChoice ChooseControlPeriod(const ContinuousPlant& lin, double h) {
  PeriodChoice out;
  const Eigen::VectorXcd lambdas = Eigen::EigenSolver<Eigen::MatrixXd>(lin.Ac, false).eigenvalues();
  out.rate = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < lambdas.size(); ++i) out.rate = std::max(out.rate, lambdas(i).real());
  const long most = std::max(1L, static_cast<long>(std::floor(kDefaultDt / h + 1e-9)));
  long k = most;
  // A rate within round-off of zero (a free joint, an undamped oscillation) does not grow.
  const bool unstable = out.rate > 1e-9;
  if (unstable) {
    const double longest = std::log(kMaxPeriodGrowth) / out.rate;
    if (h > longest * (1 + 1e-12))
      throw ConfigError(Format("the model's fastest unstable mode (rate %.4g 1/s) grows by %.4g per timestep of %g s, "
                               "more than the %g per control period the learner starts from; give the model a "
                               "timestep of at most %.3g s (or set dt)",
                               out.rate, std::exp(out.rate * h), h, kMaxPeriodGrowth, longest));
    k = std::min(most, static_cast<long>(std::floor(longest / h + 1e-9)));
  }
  out.dt = std::abs(static_cast<double>(k) * h - kDefaultDt) <= 1e-12 ? kDefaultDt : static_cast<double>(k) * h;
  out.growth = unstable ? std::exp(out.rate * out.dt) : 1.0;
  if (unstable && k < most)
    out.reason = Format("the fastest unstable mode (rate %.4g 1/s) grows by %.3g per period, at most %g (%ld "
                        "timesteps of %g s)",
                        out.rate, out.growth, kMaxPeriodGrowth, k, h);
  else
    out.reason = Format("the default %g s%s (%ld timesteps of %g s)", static_cast<double>(most) * h,
                        unstable ? Format(": the fastest unstable mode grows by %.3g per period, at most %g",
                                              out.growth, kMaxPeriodGrowth)
                                           .c_str()
                                     : ": no unstable mode",
                        most, h);
  return out;
}

ExplorationChoice ChooseExploration(const DiscretePlant& reference, const Eigen::MatrixXd& b, double dt,
                                    const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R, double gamma,
                                    const std::vector<double>& spread, const mjModel* m, const JointMapping& map,
                                    const OperatingPoint& op) {
  const AugmentedSystem sys = Augment(reference, b, dt);
  DareResult opt;
  try {
    opt = DiscountedDare(sys.A, sys.B, Q, R, gamma);
  } catch (const std::exception& e) {
    throw ConfigError(std::string("the linearisation at the operating point has no discounted optimum: ") + e.what());
  }
  const Eigen::MatrixXd Acl = sys.A + sys.B * opt.W;
  const Eigen::MatrixXd S = DiscountedLyapunov(Acl.transpose(), sys.B * sys.B.transpose(), gamma);
  const int nm = map.m(), n = static_cast<int>(b.cols());
  ExplorationChoice out;
  out.sigma2 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < nm; ++i) {
    if (!(spread[i] > 0) || !(S(i, i) > 0)) continue;
    const double v = spread[i] * spread[i] / S(i, i);
    if (v < out.sigma2) {
      out.sigma2 = v;
      out.reason = "exploration alone moves joint \"" + map.joint_names[i] + "\" by its initial_spread " +
                   Format("%g", spread[i]) + " (discounted closed-loop response under the linearisation's optimum)";
    }
  }
  const Eigen::MatrixXd Sc = b * S.block(2 * nm, 2 * nm, n, n) * b.transpose();
  for (int j = 0; j < map.a(); ++j) {
    const int act = map.actuators[j];
    if (!m->actuator_ctrllimited[act] || !(Sc(j, j) > 0)) continue;
    const double c = op.ctrl(act);
    const double room = std::min(c - m->actuator_ctrlrange[2 * act], m->actuator_ctrlrange[2 * act + 1] - c);
    if (!(room > 0)) continue;
    const double v = (kCtrlFraction * room) * (kCtrlFraction * room) / Sc(j, j);
    if (v < out.sigma2) {
      out.sigma2 = v;
      out.reason = "exploration alone moves actuator \"" + map.actuator_names[j] + "\"'s control by " +
                   Format("%g", kCtrlFraction) + " of its room in ctrlrange";
    }
  }
  if (!std::isfinite(out.sigma2)) throw ConfigError("no mapped joint has a positive initial_spread to scale the exploration to");
  return out;
}

}  // namespace epinet
