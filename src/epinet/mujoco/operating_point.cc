#include "epinet/mujoco/operating_point.h"

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <stdexcept>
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
  op.given_ctrl = op.ctrl;
  return op;
}

double QaccResidual(const mjModel* m, const Eigen::VectorXd& qpos, const Eigen::VectorXd& ctrl) {
  MjDataPtr data = MakeMujocoData(m);
  return MaxAbs(Residual(m, data.get(), Scalars(m), qpos, ctrl));
}

namespace {

// The range of J (columns of U with singular values above 1e-8 of the largest) and its
// orthogonal complement N, and J⁺ (the least-norm least-squares solution of J x = y is J⁺ y).
struct RangeSplit {
  Eigen::MatrixXd pinv;  // J⁺, cols × rows
  Eigen::MatrixXd null;  // N, rows × (rows − rank): the directions J cannot reach
};

RangeSplit Split(const Eigen::MatrixXd& J) {
  RangeSplit out;
  if (J.cols() == 0) {
    out.pinv = Eigen::MatrixXd::Zero(0, J.rows());
    out.null = Eigen::MatrixXd::Identity(J.rows(), J.rows());
    return out;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sv = svd.singularValues();
  int rank = 0;
  while (rank < sv.size() && sv(rank) > 1e-8 * sv(0)) ++rank;
  const Eigen::MatrixXd Ur = svd.matrixU().leftCols(rank), Vr = svd.matrixV().leftCols(rank);
  out.pinv = Vr * sv.head(rank).cwiseInverse().asDiagonal() * Ur.transpose();
  out.null = svd.matrixU().rightCols(J.rows() - rank);
  return out;
}

Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& J) { return Split(J).pinv; }

// The model with MuJoCo's clamping of ctrl to ctrlrange switched off, so that the search sees the
// control a pose needs even beyond an actuator's range (checked once it is found).
struct Unclamped {
  explicit Unclamped(const mjModel* m) : model(mj_copyModel(nullptr, m)) {
    if (!model) throw std::runtime_error("MuJoCo could not copy the model");
    model->opt.disableflags |= mjDSBL_CLAMPCTRL;
  }
  ~Unclamped() { mj_deleteModel(model); }
  Unclamped(const Unclamped&) = delete;
  Unclamped& operator=(const Unclamped&) = delete;
  mjModel* model;
};

std::string Vector(const Eigen::VectorXd& v) {
  std::string out;
  for (int i = 0; i < v.size(); ++i) out += (i ? ", " : "") + Num(v(i));
  return "[" + out + "]";
}

std::string JointOfDof(const mjModel* m, int dof) { return MujocoName(m, mjOBJ_JOINT, m->dof_jntid[dof]); }

}  // namespace

OperatingPoint FindEquilibrium(const mjModel* model, OperatingPoint op, const std::vector<int>& holding, double tol) {
  const Unclamped unclamped(model);
  const mjModel* m = unclamped.model;
  const ScalarDofs s = Scalars(m);
  MjDataPtr data = MakeMujocoData(m);
  mjData* d = data.get();
  op.given_qpos = op.qpos;
  op.given_ctrl = op.ctrl;
  Eigen::VectorXd q = op.qpos, c = op.ctrl;
  Eigen::VectorXd r = Residual(m, d, s, q, c);
  op.given_residual = MaxAbs(r);
  constexpr double eps = 1e-6;
  const int ns = s.size(), nh = static_cast<int>(holding.size());
  Eigen::MatrixXd Jq(ns, ns), Ju(ns, nh);
  int it = 0;
  for (; it < 100 && MaxAbs(r) > tol; ++it) {
    for (int k = 0; k < ns; ++k) {
      Eigen::VectorXd qp = q, qm = q;
      qp(s.qpos_adr[k]) += eps;
      qm(s.qpos_adr[k]) -= eps;
      Jq.col(k) = (Residual(m, d, s, qp, c) - Residual(m, d, s, qm, c)) / (2 * eps);
    }
    for (int k = 0; k < nh; ++k) {
      Eigen::VectorXd cp = c, cm = c;
      cp(holding[k]) += eps;
      cm(holding[k]) -= eps;
      Ju.col(k) = (Residual(m, d, s, q, cp) - Residual(m, d, s, q, cm)) / (2 * eps);
    }
    // What the holding actuators cannot cancel (r projected off the range of J_u) moves the pose,
    // by the least-norm step (directions that do not change qacc, e.g. a free cart's position,
    // stay put); the least-norm change of the holding control cancels the rest.
    // In the coordinates N of the part J_u cannot reach (none when the actuators reach every dof,
    // so that the pose then stays exactly where it is).
    const RangeSplit u = Split(Ju);
    const Eigen::MatrixXd& JuPinv = u.pinv;
    Eigen::VectorXd dq = u.null.cols() ? Eigen::VectorXd(-PseudoInverse(u.null.transpose() * Jq) *
                                                         (u.null.transpose() * r))
                                       : Eigen::VectorXd::Zero(ns);
    // Trust region: at most kMaxStep per joint and step, so that a near-singular Jacobian never
    // throws the pose to a far equilibrium (or out of the model's range).
    constexpr double kMaxStep = 0.2;
    const double biggest = dq.size() ? dq.cwiseAbs().maxCoeff() : 0.0;
    if (biggest > kMaxStep) dq *= kMaxStep / biggest;
    const Eigen::VectorXd du = -JuPinv * (r + Jq * dq);
    double alpha = 1.0;
    bool improved = false;
    for (int ls = 0; ls < 30; ++ls, alpha *= 0.5) {
      Eigen::VectorXd qt = q, ct = c;
      for (int k = 0; k < ns; ++k) qt(s.qpos_adr[k]) += alpha * dq(k);
      for (int k = 0; k < nh; ++k) ct(holding[k]) += alpha * du(k);
      const Eigen::VectorXd rt = Residual(m, d, s, qt, ct);
      if (rt.allFinite() && rt.norm() < r.norm()) {
        q = qt;
        c = ct;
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
    // Name the degree of freedom left accelerating, and whether an actuator reaches it.
    int worst = 0;
    r.cwiseAbs().maxCoeff(&worst);
    const int dof = s.dof_adr[worst];
    bool reached = false;
    for (int k = 0; k < nh; ++k) reached = reached || std::abs(Ju(worst, k)) > 0;
    throw ConfigError("no equilibrium near the operating pose (" + op.source + "): joint \"" + JointOfDof(m, dof) +
                      "\" keeps |qacc| = " + Num(std::abs(r(worst))) + " > " + Num(tol) + " at ctrl = " + Vector(c) +
                      (nh == 0 ? " (no actuator may hold the pose)"
                               : reached ? " (neither the pose nor the holding control cancels it)"
                                         : " (no holding actuator reaches it, and no pose cancels it)") +
                      "; give a pose with its holding ctrl as a keyframe");
  }
  // The constraints a found equilibrium must meet: the holding control within each limited
  // actuator's ctrlrange, the pose within each limited joint's range.
  for (int k = 0; k < nh; ++k) {
    const int a = holding[k];
    if (!model->actuator_ctrllimited[a]) continue;
    const double lo = model->actuator_ctrlrange[2 * a], hi = model->actuator_ctrlrange[2 * a + 1];
    if (c(a) < lo || c(a) > hi)
      throw ConfigError("no equilibrium within the actuators' range at the operating pose (" + op.source +
                        "): holding it needs ctrl = " + Num(c(a)) + " on actuator \"" +
                        MujocoName(model, mjOBJ_ACTUATOR, a) + "\", outside its ctrlrange [" + Num(lo) + ", " +
                        Num(hi) + "]; give a pose it can hold as a keyframe");
  }
  for (int j = 0; j < model->njnt; ++j) {
    if (!model->jnt_limited[j] || (model->jnt_type[j] != mjJNT_SLIDE && model->jnt_type[j] != mjJNT_HINGE)) continue;
    const double v = q(model->jnt_qposadr[j]), lo = model->jnt_range[2 * j], hi = model->jnt_range[2 * j + 1];
    if (v < lo || v > hi)
      throw ConfigError("the equilibrium near the operating pose (" + op.source + ") puts joint \"" +
                        MujocoName(model, mjOBJ_JOINT, j) + "\" at " + Num(v) + ", outside its range [" + Num(lo) +
                        ", " + Num(hi) + "]; give a pose within the joint ranges as a keyframe");
  }
  op.qpos = q;
  op.ctrl = c;
  op.pose_change = 0.0;
  for (int k = 0; k < ns; ++k)
    op.pose_change = std::max(op.pose_change, std::abs(q(s.qpos_adr[k]) - op.given_qpos(s.qpos_adr[k])));
  op.ctrl_change = (c - op.given_ctrl).size() ? (c - op.given_ctrl).cwiseAbs().maxCoeff() : 0.0;
  return op;
}

std::vector<std::string> ContactsAt(const mjModel* m, const OperatingPoint& op) {
  MjDataPtr data = MakeMujocoData(m);
  mjData* d = data.get();
  for (int i = 0; i < m->nq; ++i) d->qpos[i] = op.qpos(i);
  for (int i = 0; i < m->nu; ++i) d->ctrl[i] = op.ctrl(i);
  mj_forward(m, d);
  std::vector<std::string> out;
  for (int i = 0; i < d->ncon; ++i)
    out.push_back(MujocoName(m, mjOBJ_GEOM, d->contact[i].geom1) + " / " + MujocoName(m, mjOBJ_GEOM, d->contact[i].geom2));
  return out;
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
