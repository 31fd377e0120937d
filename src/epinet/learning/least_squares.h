// The least-squares solve of the Bellman regression Φθ ≈ c (paper §II; docs/method.md §2):
// T × p, p = (n'+n)(n'+n+1)/2, solved after column equilibration with a rank check.
#pragma once

#include <Eigen/Dense>
#include <string>

namespace epinet {

// How the regression Φθ ≈ c is solved.
//  kQR:      Householder QR (blocked, fast) of the column-equilibrated Φ, rank checked on diag(R);
//  kColPivQR: column-pivoting (rank-revealing) Householder QR;
//  kNormal:  normal equations (squares cond(Φ); for comparison only).
enum class LstsqSolver { kQR, kColPivQR, kNormal };
const char* ToString(LstsqSolver s);
// @throws std::invalid_argument for an unknown name.
LstsqSolver ParseLstsqSolver(const std::string& name);

struct LstsqResult {
  Eigen::VectorXd theta;
  int rank = 0;
  double cond_estimate = 0.0;
  bool full_rank = false;
};
// Solves Φθ ≈ y; Φ is overwritten (factorised in place).
LstsqResult SolveLeastSquares(Eigen::MatrixXd& Phi, const Eigen::VectorXd& y, LstsqSolver solver);

}  // namespace epinet
