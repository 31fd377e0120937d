#include "epinet/learning/transitions.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "epinet/learning/learner_loop.h"
#include "epinet/learning/quadratic_features.h"

namespace epinet {

TransitionBuffer::TransitionBuffer(int state_dim, int input_dim) : ns_(state_dim), n_(input_dim) {
  if (state_dim < 1 || input_dim < 1) throw std::invalid_argument("TransitionBuffer: empty dimensions");
}

void TransitionBuffer::Grow(int capacity) {
  const int cap = std::max(capacity, std::max(64, 2 * static_cast<int>(c_.size())));
  Z_.conservativeResize(ns_ + n_, cap);
  next_.conservativeResize(ns_, cap);
  c_.conservativeResize(cap);
}

void TransitionBuffer::Add(const Eigen::VectorXd& Omega, const Eigen::VectorXd& u, double c,
                           const Eigen::VectorXd& next) {
  if (size_ >= c_.size()) Grow(size_ + 1);
  Z_.col(size_).head(ns_) = Omega;
  Z_.col(size_).tail(n_) = u;
  next_.col(size_) = next;
  c_(size_) = c;
  ++size_;
}

void BuildBellmanRegression(const TransitionBuffer& buf, const Eigen::MatrixXd& W, double gamma,
                            Eigen::MatrixXd& Phi) {
  const int ns = buf.state_dim(), n = buf.input_dim(), N = ns + n;
  const int T = buf.size(), p = FeatureCount(N);
  Phi.resize(T, p);  // Φ: T × p, p = (n'+n)(n'+n+1)/2
  Eigen::VectorXd z(N), z_next(N), row(p);
  const auto Z = buf.Z();
  const auto Next = buf.Next();
  for (int t = 0; t < T; ++t) {
    z = Z.col(t);
    z_next.head(ns) = Next.col(t);
    z_next.tail(n).noalias() = W * Next.col(t);  // the evaluated policy's action at Ω_{t+1}
    BellmanFeatures(z, z_next, gamma, row);
    Phi.row(t) = row.transpose();
  }
}

Evaluation EvaluatePolicy(const TransitionBuffer& buf, const Eigen::MatrixXd& W, double gamma,
                          LstsqSolver solver) {
  Eigen::MatrixXd Phi;
  BuildBellmanRegression(buf, W, gamma, Phi);
  const Eigen::VectorXd y = buf.cost();
  Evaluation ev;
  ev.ls = SolveLeastSquares(Phi, y, solver);
  if (ev.ls.full_rank) ev.H = UnpackSymmetric(ev.ls.theta, buf.state_dim() + buf.input_dim());
  return ev;
}

AdmissibilityCertificate CertifyFromQFunction(const Eigen::MatrixXd& H, const Eigen::MatrixXd& W,
                                              const CostWeights& cost, double gamma) {
  AdmissibilityCertificate out;
  const int n = static_cast<int>(W.rows()), ns = static_cast<int>(W.cols());
  const double eps = std::numeric_limits<double>::epsilon();
  if (!H.allFinite()) {
    out.reason = "the learned Q-function is not finite";
    return out;
  }
  // Eigenvalues of a symmetric matrix are known to ~eps‖·‖ (times the size).
  auto positive = [&](const Eigen::MatrixXd& S) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (S + S.transpose()), Eigen::EigenvaluesOnly);
    const Eigen::VectorXd ev = es.eigenvalues();
    const double tol = 100.0 * eps * S.rows() * std::max(ev.cwiseAbs().maxCoeff(), 1e-300);
    return std::make_pair(ev(0) > tol, ev(0));
  };
  const auto h22 = positive(H.bottomRightCorner(n, n));
  if (!h22.first) {
    std::ostringstream m;
    m << "H22 is not positive definite (smallest eigenvalue " << h22.second << ")";
    out.reason = m.str();
    return out;
  }
  Eigen::MatrixXd IW(ns + n, ns);  // [I; W]
  IW << Eigen::MatrixXd::Identity(ns, ns), W;
  const Eigen::MatrixXd P = IW.transpose() * H * IW;
  const auto pd = positive(P);
  if (!pd.first) {
    std::ostringstream m;
    m << "the value matrix P = [I; W]'H[I; W] is not positive definite (smallest eigenvalue " << pd.second << ")";
    out.reason = m.str();
    return out;
  }
  out.admissible = true;
  // λ = λ_min(L⁻¹ Qbar L⁻ᵀ), P = L L'.
  const Eigen::MatrixXd Ps = 0.5 * (P + P.transpose());
  Eigen::LLT<Eigen::MatrixXd> llt(Ps);
  const Eigen::MatrixXd Qbar = cost.Q + W.transpose() * cost.R * W;
  Eigen::MatrixXd X = llt.matrixL().solve(Qbar);
  X = llt.matrixL().solve(X.transpose()).eval();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (X + X.transpose()), Eigen::EigenvaluesOnly);
  const double lambda = std::clamp(es.eigenvalues()(0), 0.0, 1.0);
  out.gamma_bound = lambda < 1.0 ? gamma / (1.0 - lambda) : std::numeric_limits<double>::infinity();
  return out;
}

RolloutOutcome CollectRollouts(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                               const Eigen::MatrixXd& W, const RolloutRequest& req, Rng& rng,
                               TransitionBuffer& buf) {
  if (req.length < 1 || req.total_steps < 1) throw std::invalid_argument("CollectRollouts: empty request");
  const int n = plant.input_dim();
  std::normal_distribution<double> noise(0.0, std::sqrt(req.sigma2));
  RolloutOutcome out;
  Eigen::VectorXd Omega, u(n);
  int recorded = 0;
  while (recorded < req.total_steps) {
    Omega = D.Sample(rng);
    plant.Reset(Omega);
    ++out.rollouts;
    const double limit = req.growth_cut > 0 ? req.growth_cut * std::max(req.scale, Omega.norm())
                                            : std::numeric_limits<double>::infinity();
    const int L = std::min(req.length, req.total_steps - recorded);
    bool cut = false;
    for (int t = 0; t < L; ++t) {
      u.noalias() = W * Omega;
      for (int i = 0; i < n; ++i) u(i) += noise(rng);
      const double c = Omega.dot(cost.Q * Omega) + u.dot(cost.R * u);
      const Eigen::VectorXd& next = plant.Step(u);
      ++out.steps;
      const StateCheck check = CheckState(next, req.divergence_bound, req.fell, limit);
      if (check.cut == StateCut::kNone) {
        buf.Add(Omega, u, c, next);
        out.cost += c;
        ++recorded;
        Omega = next;
        continue;
      }
      if (check.cut != StateCut::kFell) out.grew = true;
      out.message = DescribeCut(check, req.divergence_bound, req.growth_cut) + " at step " + std::to_string(t) +
                    " of rollout " + std::to_string(out.rollouts - 1);
      cut = true;
      break;
    }
    if (cut) {
      ++out.cuts;
      if (req.cut_is_fatal) break;
      // A rollout cut at its first step records nothing; avoid an endless loop.
      if (out.cuts > 4 * (req.total_steps / req.length + 4)) break;
    }
  }
  return out;
}

RolloutRequest RolloutRequestFor(const PolicyIterationSettings& ps, int length, int total_steps) {
  RolloutRequest req;
  req.length = length;
  req.total_steps = total_steps;
  req.sigma2 = ps.sigma2;
  req.divergence_bound = ps.divergence_bound;
  req.fell = ps.fell;
  return req;
}

double InitialStateScale(const InitialStateDistribution& D) {
  return std::sqrt(D.SecondMoment().trace());
}

}  // namespace epinet
