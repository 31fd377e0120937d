#include "epinet/learning/least_squares.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace epinet {

const char* ToString(LstsqSolver s) {
  switch (s) {
    case LstsqSolver::kQR: return "qr";
    case LstsqSolver::kColPivQR: return "colpiv_qr";
    case LstsqSolver::kNormal: return "normal";
  }
  return "unknown";
}

LstsqSolver ParseLstsqSolver(const std::string& name) {
  if (name == "qr") return LstsqSolver::kQR;
  if (name == "colpiv_qr") return LstsqSolver::kColPivQR;
  if (name == "normal") return LstsqSolver::kNormal;
  throw std::invalid_argument("unknown solver \"" + name + "\" (expected qr, colpiv_qr or normal)");
}

LstsqResult SolveLeastSquares(Eigen::MatrixXd& Phi, const Eigen::VectorXd& y, LstsqSolver solver) {
  const Eigen::Index T = Phi.rows(), p = Phi.cols();
  const double eps = std::numeric_limits<double>::epsilon();
  LstsqResult out;
  // Column equilibration: the features of Ψ, ν, x and u differ by orders of magnitude.
  Eigen::VectorXd scale = Phi.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < p; ++j) {
    if (!(scale(j) > 0.0) || !std::isfinite(scale(j))) scale(j) = 1.0;
    Phi.col(j) /= scale(j);
  }
  auto finish_from_diag = [&](const Eigen::VectorXd& d) {
    const double dmax = d.size() ? d.maxCoeff() : 0.0;
    const double thresh = dmax * static_cast<double>(std::max(T, p)) * eps;
    out.rank = static_cast<int>((d.array() > thresh).count());
    out.cond_estimate = (d.size() && d.minCoeff() > 0.0) ? dmax / d.minCoeff()
                                                         : std::numeric_limits<double>::infinity();
    out.full_rank = (T >= p) && out.rank == p;
  };
  switch (solver) {
    case LstsqSolver::kQR: {
      Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(Phi);  // in place
      finish_from_diag(qr.matrixQR().diagonal().cwiseAbs());
      if (out.full_rank) out.theta = qr.solve(y);
      break;
    }
    case LstsqSolver::kColPivQR: {
      Eigen::ColPivHouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(Phi);
      finish_from_diag(qr.matrixQR().diagonal().cwiseAbs());
      if (out.full_rank) out.theta = qr.solve(y);
      break;
    }
    case LstsqSolver::kNormal: {
      Eigen::MatrixXd G = Eigen::MatrixXd::Zero(p, p);
      G.selfadjointView<Eigen::Lower>().rankUpdate(Phi.transpose());
      Eigen::LDLT<Eigen::MatrixXd> ldlt(G.selfadjointView<Eigen::Lower>());
      finish_from_diag(ldlt.vectorD().cwiseAbs().cwiseSqrt());
      if (out.full_rank) out.theta = ldlt.solve(Phi.transpose() * y);
      break;
    }
  }
  if (out.full_rank) out.theta.array() /= scale.array();
  return out;
}

}  // namespace epinet
