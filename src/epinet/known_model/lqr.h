// Known-model numerics for discounted linear-quadratic control (docs/method.md §1). The learner
// never calls these: tests, reports and the reference optimum W* do.
#pragma once

#include <Eigen/Dense>

namespace epinet {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using MatRef = const Eigen::Ref<const MatrixXd>&;

// ρ(M) = max |λ_i(M)|.
double SpectralRadius(MatRef M);

// A policy u = W Ω is admissible iff sqrt(γ) ρ(A + B W) < 1 (its Q-function is finite).
bool IsAdmissible(MatRef A, MatRef B, MatRef W, double gamma);

struct DareResult {
  MatrixXd W;  // optimal gain, u = W Ω (W = −K in Drake's sign convention)
  MatrixXd P;  // value matrix, J(Ω0) = Ω0' P Ω0
  int iterations = 0;
};

// Discounted discrete algebraic Riccati equation
//   P = Q + γA'PA − γ²A'PB (R + γB'PB)⁻¹ B'PA,   W* = −γ (R + γB'PB)⁻¹ B'PA,
// i.e. the ordinary DARE for (√γ A, √γ B, Q, R), solved by the structure-preserving doubling
// algorithm (Chu, Fan & Lin, 2005), which converges quadratically.
// @throws std::invalid_argument if shapes disagree, R is not positive definite, Q is not
//         symmetric positive semi-definite, (√γA, √γB) is not stabilisable or (Q, √γA) is not
//         detectable (PBH tests), or the doubling fails to converge.
DareResult DiscountedDare(MatRef A, MatRef B, MatRef Q, MatRef R, double gamma);

// Discounted Stein (discrete Lyapunov) equation  P = Qbar + γ Acl' P Acl, by a complex Schur
// decomposition of √γ Acl and column-wise triangular substitution (Bartels–Stewart).
// @throws std::domain_error if sqrt(γ) ρ(Acl) ≥ 1 (no finite solution).
MatrixXd DiscountedLyapunov(MatRef Acl, MatRef Qbar, double gamma);

// P_W = Q + W'RW + γ (A+BW)' P_W (A+BW) (docs/method.md §1). @throws std::domain_error if W is not
// admissible.
MatrixXd PolicyValue(MatRef A, MatRef B, MatRef Q, MatRef R, MatRef W, double gamma);

// H = [[Q + γA'PA, γA'PB], [γB'PA, R + γB'PB]],  (n'+n) × (n'+n).
MatrixXd QFunction(MatRef A, MatRef B, MatRef Q, MatRef R, MatRef P, double gamma);

// J = E[Ω0' P Ω0] = tr(P E[Ω0 Ω0']).
double ExpectedCost(MatRef P, MatRef second_moment);

}  // namespace epinet
