// The greedy (policy-improvement) step of Algorithm 1: the policy that minimises a quadratic
// Q-function Q(Ω, u) = [Ω; u]' H [Ω; u] over u (paper §II, eq. for W_{k+1}; docs/method.md §1).
#pragma once

#include <Eigen/Dense>

namespace epinet {

// W⁺ = −H22⁻¹ H21, by a Cholesky factorisation of H22 (never an explicit inverse);
// n = input dimension, H is (n'+n) × (n'+n).
// @throws std::invalid_argument if H is not square or n is out of range;
// @throws std::domain_error if H22 is not positive definite.
Eigen::MatrixXd GreedyPolicy(const Eigen::Ref<const Eigen::MatrixXd>& H, int n);

}  // namespace epinet
