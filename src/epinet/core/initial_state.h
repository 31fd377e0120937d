// The initial-state distribution D of the episodes (docs/method.md §2): Ω0 = mean + U(−h, h)
// elementwise.
#pragma once

#include <Eigen/Dense>
#include <random>

namespace epinet {

using Rng = std::mt19937_64;

struct InitialStateDistribution {
  Eigen::VectorXd mean;        // n'
  Eigen::VectorXd half_width;  // n', entries ≥ 0; 0 = deterministic component

  Eigen::VectorXd Sample(Rng& rng) const {
    Eigen::VectorXd s = mean;
    for (Eigen::Index i = 0; i < s.size(); ++i)
      if (half_width(i) > 0.0) s(i) += std::uniform_real_distribution<double>(-half_width(i), half_width(i))(rng);
    return s;
  }
  // E[Ω0 Ω0'] = mean mean' + diag(h²/3).
  Eigen::MatrixXd SecondMoment() const {
    Eigen::MatrixXd S = mean * mean.transpose();
    S.diagonal() += half_width.array().square().matrix() / 3.0;
    return S;
  }
};

}  // namespace epinet
