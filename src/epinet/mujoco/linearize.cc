#include "epinet/mujoco/linearize.h"

#include <stdexcept>

namespace epinet {
namespace {

// Reference point: qpos0 (or the operating point's pose and control), zero velocity, zero
// control and activation, t = 0.
void SetReference(const mjModel* m, mjData* d, const OperatingPoint* op) {
  mj_resetData(m, d);
  if (!op) return;
  for (int i = 0; i < m->nq; ++i) d->qpos[i] = op->qpos(i);
  for (int i = 0; i < m->nu; ++i) d->ctrl[i] = op->ctrl(i);
}

// Perturbs coordinate `col` of z = [q (m); v (m); ctrl (a)] by `delta`.
void Perturb(const mjModel* m, const JointMapping& map, mjData* d, int col, double delta) {
  const int nm = map.m();
  (void)m;
  if (col < nm)
    d->qpos[map.qpos_adr[col]] += delta;
  else if (col < 2 * nm)
    d->qvel[map.dof_adr[col - nm]] += delta;
  else
    d->ctrl[map.actuators[col - 2 * nm]] += delta;
}

}  // namespace

ContinuousPlant LinearizeContinuous(const mjModel* m, const JointMapping& map, double eps, const OperatingPoint* op) {
  if (!(eps > 0)) throw std::invalid_argument("finite-difference step must be positive");
  const int nm = map.m(), a = map.a(), cols = 2 * nm + a;
  MjDataPtr data = MakeMujocoData(m);
  mjData* d = data.get();
  Eigen::MatrixXd J(nm, cols);  // ∂qacc_j / ∂[q; v; ctrl]
  Eigen::VectorXd plus(nm);
  for (int c = 0; c < cols; ++c) {
    for (int sign : {+1, -1}) {
      SetReference(m, d, op);
      Perturb(m, map, d, c, sign * eps);
      mj_forward(m, d);
      for (int i = 0; i < nm; ++i) {
        const double acc = d->qacc[map.dof_adr[i]];
        if (sign > 0)
          plus(i) = acc;
        else
          J(i, c) = (plus(i) - acc) / (2 * eps);
      }
    }
  }
  ContinuousPlant out;
  out.Ac = Eigen::MatrixXd::Zero(2 * nm, 2 * nm);
  out.Ac.topRightCorner(nm, nm).setIdentity();  // q̇ = v for slide and hinge joints
  out.Ac.bottomRows(nm) = J.leftCols(2 * nm);
  out.Bc = Eigen::MatrixXd::Zero(2 * nm, a);
  out.Bc.bottomRows(nm) = J.rightCols(a);
  return out;
}

DiscretePlant LinearizeDiscrete(const mjModel* m, const JointMapping& map, double dt, double eps,
                                const OperatingPoint* op) {
  if (!(eps > 0)) throw std::invalid_argument("finite-difference step must be positive");
  const int N = SubstepCount(m, dt);
  const int nm = map.m(), a = map.a(), cols = 2 * nm + a;
  MjDataPtr data = MakeMujocoData(m);
  mjData* d = data.get();
  Eigen::MatrixXd J(2 * nm, cols);
  Eigen::VectorXd plus(2 * nm);
  for (int c = 0; c < cols; ++c) {
    for (int sign : {+1, -1}) {
      SetReference(m, d, op);
      Perturb(m, map, d, c, sign * eps);
      for (int k = 0; k < N; ++k) mj_step(m, d);
      for (int i = 0; i < 2 * nm; ++i) {
        const double s = i < nm ? d->qpos[map.qpos_adr[i]] - (op ? op->qpos(map.qpos_adr[i]) : m->qpos0[map.qpos_adr[i]]) : d->qvel[map.dof_adr[i - nm]];
        if (sign > 0)
          plus(i) = s;
        else
          J(i, c) = (plus(i) - s) / (2 * eps);
      }
    }
  }
  return {J.leftCols(2 * nm), J.rightCols(a)};
}

MujocoLinearization Linearize(const mjModel* m, const JointMapping& map, double dt, double eps,
                              const OperatingPoint* op) {
  MujocoLinearization L;
  L.dt = dt;
  L.substeps = SubstepCount(m, dt);
  L.eps = eps;
  L.continuous = LinearizeContinuous(m, map, eps, op);
  L.mujoco = LinearizeDiscrete(m, map, dt, eps, op);
  L.zoh = DiscretizeZoh(L.continuous, dt);
  L.euler = DiscretizeEuler(L.continuous, dt);
  return L;
}

double RelativeDifference(const DiscretePlant& X, const DiscretePlant& Y) {
  Eigen::MatrixXd x(X.Ad.rows(), X.Ad.cols() + X.Bd.cols()), y(Y.Ad.rows(), Y.Ad.cols() + Y.Bd.cols());
  x << X.Ad, X.Bd;
  y << Y.Ad, Y.Bd;
  return (x - y).norm() / y.norm();
}

}  // namespace epinet
