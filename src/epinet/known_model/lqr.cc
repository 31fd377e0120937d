#include "epinet/known_model/lqr.h"

#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>
#include <string>

namespace epinet {
namespace {

using CMatrix = Eigen::MatrixXcd;

void RequireSquare(MatRef M, const char* name) {
  if (M.rows() != M.cols())
    throw std::invalid_argument(std::string(name) + " must be square, got " +
                                std::to_string(M.rows()) + "×" + std::to_string(M.cols()));
}

void RequireFinite(MatRef M, const char* name) {
  if (!M.allFinite()) throw std::invalid_argument(std::string(name) + " has non-finite entries");
}

// Smallest singular value of a complex matrix, relative to the largest.
double RelativeSigmaMin(const CMatrix& M) {
  Eigen::JacobiSVD<CMatrix> svd(M);
  const auto& s = svd.singularValues();
  return s(s.size() - 1) / std::max(s(0), std::numeric_limits<double>::min());
}

// PBH tests on every eigenvalue of A with |λ| ≥ 1 − margin (the margin absorbs the O(√eps)
// perturbation of defective eigenvalues, e.g. the network's integrators).
void CheckStabilizableDetectable(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q) {
  const Eigen::Index n = A.rows();
  Eigen::ComplexEigenSolver<CMatrix> es(A.cast<std::complex<double>>());
  const double margin = 1e-6, rank_tol = 1e-9;
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::complex<double> lambda = es.eigenvalues()(i);
    if (std::abs(lambda) < 1.0 - margin) continue;
    CMatrix shifted = A.cast<std::complex<double>>() - lambda * CMatrix::Identity(n, n);
    CMatrix ctrl(n, n + B.cols());
    ctrl << shifted, B.cast<std::complex<double>>();
    if (RelativeSigmaMin(ctrl.adjoint()) < rank_tol)
      throw std::invalid_argument("DARE: (sqrt(gamma) A, sqrt(gamma) B) is not stabilisable (mode |λ| = " +
                                  std::to_string(std::abs(lambda)) + ")");
    CMatrix obs(2 * n, n);
    obs << shifted, Q.cast<std::complex<double>>();
    if (RelativeSigmaMin(obs) < rank_tol)
      throw std::invalid_argument("DARE: (Q, sqrt(gamma) A) is not detectable (mode |λ| = " +
                                  std::to_string(std::abs(lambda)) + ")");
  }
}

}  // namespace

double SpectralRadius(MatRef M) {
  RequireSquare(M, "matrix");
  if (M.size() == 0) return 0.0;
  Eigen::EigenSolver<MatrixXd> es(M, /*computeEigenvectors=*/false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

bool IsAdmissible(MatRef A, MatRef B, MatRef W, double gamma) {
  const MatrixXd Acl = A + B * W;
  if (!Acl.allFinite()) return false;
  return std::sqrt(gamma) * SpectralRadius(Acl) < 1.0;
}

DareResult DiscountedDare(MatRef A_in, MatRef B_in, MatRef Q, MatRef R, double gamma) {
  RequireSquare(A_in, "A");
  RequireSquare(Q, "Q");
  RequireSquare(R, "R");
  RequireFinite(A_in, "A");
  RequireFinite(B_in, "B");
  RequireFinite(Q, "Q");
  RequireFinite(R, "R");
  const Eigen::Index n = A_in.rows(), k = B_in.cols();
  if (B_in.rows() != n || Q.rows() != n || R.rows() != k)
    throw std::invalid_argument("DARE: shapes of A, B, Q, R disagree");
  if (!(gamma > 0.0 && gamma <= 1.0)) throw std::invalid_argument("DARE: gamma must lie in (0, 1]");
  if (!Q.isApprox(Q.transpose(), 1e-12)) throw std::invalid_argument("DARE: Q is not symmetric");
  Eigen::SelfAdjointEigenSolver<MatrixXd> qeig(0.5 * (Q + Q.transpose()), Eigen::EigenvaluesOnly);
  if (qeig.eigenvalues().minCoeff() < -1e-12 * std::max(1.0, qeig.eigenvalues().cwiseAbs().maxCoeff()))
    throw std::invalid_argument("DARE: Q is not positive semi-definite");
  Eigen::LLT<MatrixXd> rllt(0.5 * (R + R.transpose()));
  if (rllt.info() != Eigen::Success) throw std::invalid_argument("DARE: R is not positive definite");

  const double sg = std::sqrt(gamma);
  const MatrixXd A = sg * A_in, B = sg * B_in;
  CheckStabilizableDetectable(A, B, Q);

  // SDA:  A_{j+1} = A_j (I + G_j H_j)⁻¹ A_j,  G_{j+1} = G_j + A_j (I + G_j H_j)⁻¹ G_j A_j',
  //       H_{j+1} = H_j + A_j' H_j (I + G_j H_j)⁻¹ A_j;   H_j → P.
  MatrixXd Aj = A, Gj = B * rllt.solve(B.transpose()), Hj = 0.5 * (Q + Q.transpose());
  const MatrixXd I = MatrixXd::Identity(n, n);
  DareResult result;
  bool converged = false;
  for (int it = 1; it <= 100; ++it) {
    Eigen::PartialPivLU<MatrixXd> lu(I + Gj * Hj);
    const MatrixXd X = lu.solve(Aj);            // (I + GH)⁻¹ A
    const MatrixXd Y = lu.solve(Gj);            // (I + GH)⁻¹ G
    const MatrixXd Hn = Hj + Aj.transpose() * Hj * X;
    const MatrixXd Gn = Gj + Aj * Y * Aj.transpose();
    Aj = Aj * X;
    const double change = (Hn - Hj).norm();
    Hj = 0.5 * (Hn + Hn.transpose());
    Gj = 0.5 * (Gn + Gn.transpose());
    result.iterations = it;
    if (!Hj.allFinite()) break;
    if (change <= 1e-15 * Hj.norm()) {
      converged = true;
      break;
    }
  }
  if (!converged) throw std::invalid_argument("DARE: doubling iteration did not converge");
  result.P = Hj;
  const MatrixXd S = R + B.transpose() * result.P * B;
  result.W = -S.llt().solve(B.transpose() * result.P * A);
  return result;
}

MatrixXd DiscountedLyapunov(MatRef Acl, MatRef Qbar, double gamma) {
  RequireSquare(Acl, "Acl");
  const Eigen::Index n = Acl.rows();
  if (Qbar.rows() != n || Qbar.cols() != n) throw std::invalid_argument("Lyapunov: shapes disagree");
  const MatrixXd M = std::sqrt(gamma) * Acl;
  if (!M.allFinite() || SpectralRadius(M) >= 1.0)
    throw std::domain_error("Lyapunov: sqrt(gamma) rho(Acl) >= 1, the policy is not admissible");
  // M = U T U*;  X = U* P U solves X = C + T* X T with C = U* Qbar U.
  Eigen::ComplexSchur<CMatrix> schur(M.cast<std::complex<double>>());
  const CMatrix& U = schur.matrixU();
  const CMatrix& T = schur.matrixT();
  const CMatrix C = U.adjoint() * Qbar.cast<std::complex<double>>() * U;
  const CMatrix Tstar = T.adjoint();  // lower triangular
  CMatrix X = CMatrix::Zero(n, n);
  Eigen::VectorXcd acc(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    // (I − T_jj T*) x_j = c_j + T* Σ_{l<j} x_l T_lj
    acc.setZero();
    for (Eigen::Index l = 0; l < j; ++l) acc += X.col(l) * T(l, j);
    Eigen::VectorXcd rhs = C.col(j) + Tstar * acc;
    CMatrix L = CMatrix::Identity(n, n) - T(j, j) * Tstar;
    X.col(j) = L.triangularView<Eigen::Lower>().solve(rhs);
  }
  MatrixXd P = (U * X * U.adjoint()).real();
  return 0.5 * (P + P.transpose());
}

MatrixXd PolicyValue(MatRef A, MatRef B, MatRef Q, MatRef R, MatRef W, double gamma) {
  if (W.rows() != B.cols() || W.cols() != A.rows())
    throw std::invalid_argument("PolicyValue: W has shape " + std::to_string(W.rows()) + "×" +
                                std::to_string(W.cols()) + ", expected " +
                                std::to_string(B.cols()) + "×" + std::to_string(A.rows()));
  const MatrixXd Acl = A + B * W;
  const MatrixXd Qbar = Q + W.transpose() * R * W;
  return DiscountedLyapunov(Acl, Qbar, gamma);
}

MatrixXd QFunction(MatRef A, MatRef B, MatRef Q, MatRef R, MatRef P, double gamma) {
  const Eigen::Index ns = A.rows(), n = B.cols();
  MatrixXd H(ns + n, ns + n);
  const MatrixXd PA = P * A, PB = P * B;
  H.topLeftCorner(ns, ns) = Q + gamma * A.transpose() * PA;
  H.topRightCorner(ns, n) = gamma * A.transpose() * PB;
  H.bottomLeftCorner(n, ns) = H.topRightCorner(ns, n).transpose();
  H.bottomRightCorner(n, n) = R + gamma * B.transpose() * PB;
  return 0.5 * (H + H.transpose());
}

double ExpectedCost(MatRef P, MatRef second_moment) {
  return (P.array() * second_moment.array()).sum();
}

}  // namespace epinet
