#include "epinet/mujoco/operating_point.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "epinet/core/error.h"

namespace epinet {
namespace {

// Slide and hinge joints: their qpos address equals a dof of their own.
struct ScalarDofs {
  std::vector<int> qpos_adr, dof_adr;
  int size() const { return static_cast<int>(qpos_adr.size()); }
};

ScalarDofs Scalars(const mjModel* m) {
  ScalarDofs s;
  for (int j = 0; j < m->njnt; ++j)
    if (m->jnt_type[j] == mjJNT_SLIDE || m->jnt_type[j] == mjJNT_HINGE) {
      s.qpos_adr.push_back(m->jnt_qposadr[j]);
      s.dof_adr.push_back(m->jnt_dofadr[j]);
    }
  return s;
}

Eigen::VectorXd Residual(const mjModel* m, mjData* d, const ScalarDofs& s, const Eigen::VectorXd& qpos,
                         const Eigen::VectorXd& ctrl) {
  mj_resetData(m, d);
  for (int i = 0; i < m->nq; ++i) d->qpos[i] = qpos(i);
  for (int i = 0; i < m->nu; ++i) d->ctrl[i] = ctrl(i);
  mj_forward(m, d);
  Eigen::VectorXd r(s.size());
  for (int i = 0; i < s.size(); ++i) r(i) = d->qacc[s.dof_adr[i]];
  return r;
}

double MaxAbs(const Eigen::VectorXd& v) { return v.size() ? v.cwiseAbs().maxCoeff() : 0.0; }

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

OperatingPoint StartingPoint(const mjModel* m, const std::string& keyframe) {
  OperatingPoint op;
  op.nv = m->nv;
  op.qpos = Eigen::Map<const Eigen::VectorXd>(m->qpos0, m->nq);
  op.ctrl = Eigen::VectorXd::Zero(m->nu);
  if (!keyframe.empty()) {
    const int k = mj_name2id(m, mjOBJ_KEY, keyframe.c_str());
    if (k < 0) {
      std::string names;
      for (int i = 0; i < m->nkey; ++i) names += (names.empty() ? "" : ", ") + MujocoName(m, mjOBJ_KEY, i);
      throw ConfigError("the model has no keyframe named \"" + keyframe + "\" (it has: " +
                        (names.empty() ? std::string("none") : names) + ")");
    }
    op.source = "keyframe " + keyframe;
    op.qpos = Eigen::Map<const Eigen::VectorXd>(m->key_qpos + k * m->nq, m->nq);
    op.ctrl = Eigen::Map<const Eigen::VectorXd>(m->key_ctrl + k * m->nu, m->nu);
  }
  op.given_qpos = op.qpos;
  return op;
}

double QaccResidual(const mjModel* m, const Eigen::VectorXd& qpos, const Eigen::VectorXd& ctrl) {
  MjDataPtr data = MakeMujocoData(m);
  return MaxAbs(Residual(m, data.get(), Scalars(m), qpos, ctrl));
}

OperatingPoint FindEquilibrium(const mjModel* m, OperatingPoint op, double tol) {
  const ScalarDofs s = Scalars(m);
  MjDataPtr data = MakeMujocoData(m);
  mjData* d = data.get();
  op.given_qpos = op.qpos;
  Eigen::VectorXd q = op.qpos;
  Eigen::VectorXd r = Residual(m, d, s, q, op.ctrl);
  op.given_residual = MaxAbs(r);
  constexpr double eps = 1e-6;
  const int ns = s.size();
  int it = 0;
  for (; it < 100 && MaxAbs(r) > tol; ++it) {
    Eigen::MatrixXd J(ns, ns);
    for (int c = 0; c < ns; ++c) {
      Eigen::VectorXd qp = q, qm = q;
      qp(s.qpos_adr[c]) += eps;
      qm(s.qpos_adr[c]) -= eps;
      J.col(c) = (Residual(m, d, s, qp, op.ctrl) - Residual(m, d, s, qm, op.ctrl)) / (2 * eps);
    }
    // Least-norm step: directions that do not change qacc (e.g. a free cart's position) stay put.
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(ns, ns);
    cod.setThreshold(1e-8);  // relative to the largest pivot; set before the factorisation
    cod.compute(J);
    Eigen::VectorXd step = -cod.solve(r);
    // Trust region: at most kMaxStep per joint and step, so that a near-singular Jacobian never
    // throws the pose to a far equilibrium (or out of the model's range).
    constexpr double kMaxStep = 0.2;
    const double biggest = step.size() ? step.cwiseAbs().maxCoeff() : 0.0;
    if (biggest > kMaxStep) step *= kMaxStep / biggest;
    double alpha = 1.0;
    bool improved = false;
    for (int ls = 0; ls < 30; ++ls, alpha *= 0.5) {
      Eigen::VectorXd qt = q;
      for (int c = 0; c < ns; ++c) qt(s.qpos_adr[c]) += alpha * step(c);
      const Eigen::VectorXd rt = Residual(m, d, s, qt, op.ctrl);
      if (rt.allFinite() && rt.norm() < r.norm()) {
        q = qt;
        r = rt;
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  op.iterations = it;
  op.qacc_residual = MaxAbs(r);
  if (!(op.qacc_residual <= tol)) {
    std::string ctrl;
    for (int i = 0; i < op.ctrl.size(); ++i) ctrl += (i ? ", " : "") + Num(op.ctrl(i));
    throw ConfigError("no equilibrium near the operating pose (" + op.source + "): max |qacc| stays at " +
                      Num(op.qacc_residual) + " > " + Num(tol) + " at ctrl = [" + ctrl +
                      "]; give a pose with its holding ctrl as a keyframe");
  }
  op.qpos = q;
  op.pose_change = 0.0;
  for (int c = 0; c < ns; ++c)
    op.pose_change = std::max(op.pose_change, std::abs(q(s.qpos_adr[c]) - op.given_qpos(s.qpos_adr[c])));
  return op;
}

nlohmann::json OperatingPointJson(const OperatingPoint& op) {
  auto vec = [](const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  return {{"source", op.source},
          {"qpos", vec(op.qpos)},
          {"qvel", std::vector<double>(static_cast<std::size_t>(op.nv), 0.0)},
          {"ctrl", vec(op.ctrl)},
          {"qacc_residual", op.qacc_residual},
          {"given_qpos", vec(op.given_qpos)},
          {"given_qacc_residual", op.given_residual},
          {"given_is_equilibrium", op.was_equilibrium()}};
}

}  // namespace epinet
