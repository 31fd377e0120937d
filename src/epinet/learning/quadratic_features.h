// Quadratic features of the Q-function regression (docs/method.md §2).
#pragma once

#include <Eigen/Dense>

namespace epinet {

// p = N(N+1)/2 unknowns for z ∈ R^N (N = n' + n).
inline int FeatureCount(int N) { return N * (N + 1) / 2; }

// φ(z): the upper triangle of z z' row by row, off-diagonal products doubled, so that
// φ(z)'θ = z' H z when θ holds the upper triangle of the symmetric H in the same order.
// Writes into `out` (length p) without allocating.
void QuadraticFeatures(const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::Ref<Eigen::VectorXd> out);

// Φ-row of the Bellman regression: φ(z) − γ φ(z_next), written into `out`.
void BellmanFeatures(const Eigen::Ref<const Eigen::VectorXd>& z,
                     const Eigen::Ref<const Eigen::VectorXd>& z_next, double gamma,
                     Eigen::Ref<Eigen::VectorXd> out);

// θ (upper triangle, row order) ↔ symmetric H (N × N).
Eigen::MatrixXd UnpackSymmetric(const Eigen::Ref<const Eigen::VectorXd>& theta, int N);
Eigen::VectorXd PackSymmetric(const Eigen::Ref<const Eigen::MatrixXd>& H);

}  // namespace epinet
