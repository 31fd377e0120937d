#include "epinet/models/linear_model.h"

#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

namespace epinet {

CartPoleParams NominalCartPole(const CartPoleParams& t) {
  CartPoleParams p = t;
  p.M = 1.4 * t.M;
  p.mp = 0.6 * t.mp;
  p.l = 1.3 * t.l;
  p.I = 1.5 * t.I;
  p.bf = 0.5 * t.bf;
  return p;
}

ContinuousPlant PointMassContinuous(const PointMassParams& p) {
  ContinuousPlant c;
  c.Ac = MatrixXd::Zero(4, 4);
  c.Ac.block(0, 2, 2, 2).setIdentity();
  c.Ac.block(2, 2, 2, 2) = -p.lambda_v * Eigen::Matrix2d::Identity();
  c.Bc = MatrixXd::Zero(4, 2);
  c.Bc.block(2, 0, 2, 2) = (1.0 / p.mass) * Eigen::Matrix2d::Identity();
  return c;
}

ContinuousPlant CartPoleContinuous(const CartPoleParams& p) {
  const double J = p.I + p.mp * p.l * p.l;
  const double den = p.I * (p.M + p.mp) + p.M * p.mp * p.l * p.l;
  ContinuousPlant c;
  // State [p, θ, v, ω].
  c.Ac = MatrixXd::Zero(4, 4);
  c.Ac(0, 2) = 1.0;
  c.Ac(1, 3) = 1.0;
  c.Ac(2, 1) = p.mp * p.mp * p.g * p.l * p.l / den;
  c.Ac(2, 2) = -J * p.bf / den;
  c.Ac(3, 1) = p.mp * p.g * p.l * (p.M + p.mp) / den;
  c.Ac(3, 2) = -p.mp * p.l * p.bf / den;  // the appendix's A_ν(2,1) is a slip (docs/method.md §4)
  c.Bc = MatrixXd::Zero(4, 1);
  c.Bc(2, 0) = J / den;
  c.Bc(3, 0) = p.mp * p.l / den;
  return c;
}

DiscretePlant DiscretizeEuler(const ContinuousPlant& c, double dt) {
  DiscretePlant d;
  d.Ad = MatrixXd::Identity(c.Ac.rows(), c.Ac.cols()) + dt * c.Ac;
  d.Bd = dt * c.Bc;
  return d;
}

DiscretePlant DiscretizeZoh(const ContinuousPlant& c, double dt) {
  const Eigen::Index s = c.Ac.rows(), a = c.Bc.cols();
  MatrixXd M = MatrixXd::Zero(s + a, s + a);
  M.topLeftCorner(s, s) = dt * c.Ac;
  M.topRightCorner(s, a) = dt * c.Bc;
  const MatrixXd E = M.exp();
  return {E.topLeftCorner(s, s), E.topRightCorner(s, a)};
}

MatrixXd LesionReadout(const MatrixXd& b, const std::vector<int>& lesion) {
  MatrixXd out = b;
  for (int j : lesion) {
    if (j < 0 || j >= b.cols())
      throw std::invalid_argument("lesion unit " + std::to_string(j) + " is out of range [0, " +
                                  std::to_string(b.cols()) + ")");
    out.col(j).setZero();
  }
  return out;
}

AugmentedSystem Augment(const DiscretePlant& plant, const MatrixXd& b, double dt,
                        const std::vector<int>& lesion) {
  const Eigen::Index s = plant.Ad.rows();
  if (plant.Ad.cols() != s || s % 2 != 0 || plant.Bd.rows() != s)
    throw std::invalid_argument("plant matrices have inconsistent shapes");
  if (b.rows() != plant.Bd.cols())
    throw std::invalid_argument("readout b has " + std::to_string(b.rows()) +
                                " rows, the plant has " + std::to_string(plant.Bd.cols()) +
                                " actuators");
  if (!(dt > 0)) throw std::invalid_argument("dt must be positive");
  const Eigen::Index n = b.cols();
  AugmentedSystem sys;
  sys.m = static_cast<int>(s / 2);
  sys.n = static_cast<int>(n);
  sys.A = MatrixXd::Zero(s + n, s + n);
  sys.A.topLeftCorner(s, s) = plant.Ad;
  sys.A.topRightCorner(s, n) = plant.Bd * LesionReadout(b, lesion);
  sys.A.bottomRightCorner(n, n).setIdentity();
  sys.B = MatrixXd::Zero(s + n, n);
  sys.B.bottomRows(n) = dt * MatrixXd::Identity(n, n);
  return sys;
}

CostWeights PointMassCost(int n, double q_psi, double s, double r) {
  CostWeights w;
  w.Q = MatrixXd::Zero(4 + n, 4 + n);
  w.Q.topLeftCorner(2, 2) = q_psi * Eigen::Matrix2d::Identity();
  w.Q.bottomRightCorner(n, n) = s * MatrixXd::Identity(n, n);
  w.R = r * MatrixXd::Identity(n, n);
  return w;
}

CostWeights CartPoleCost(int n, double rho_p, double rho_theta, double rho_v, double rho_omega,
                         double s, double r) {
  CostWeights w;
  w.Q = MatrixXd::Zero(4 + n, 4 + n);
  w.Q.diagonal().head(4) << rho_p, rho_theta, rho_v, rho_omega;
  w.Q.bottomRightCorner(n, n) = s * MatrixXd::Identity(n, n);
  w.R = r * MatrixXd::Identity(n, n);
  return w;
}

}  // namespace epinet
