#include "epinet/learning/quadratic_features.h"

#include <stdexcept>

namespace epinet {

void QuadraticFeatures(const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index N = z.size();
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < N; ++i) {
    const double zi = z(i);
    out(k++) = zi * zi;
    const double two_zi = 2.0 * zi;
    for (Eigen::Index j = i + 1; j < N; ++j) out(k++) = two_zi * z(j);
  }
}

void BellmanFeatures(const Eigen::Ref<const Eigen::VectorXd>& z,
                     const Eigen::Ref<const Eigen::VectorXd>& z_next, double gamma,
                     Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index N = z.size();
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < N; ++i) {
    const double zi = z(i), wi = z_next(i);
    const double gwi = gamma * wi;
    out(k++) = zi * zi - gwi * wi;
    const double two_zi = 2.0 * zi, two_gwi = 2.0 * gwi;
    for (Eigen::Index j = i + 1; j < N; ++j) out(k++) = two_zi * z(j) - two_gwi * z_next(j);
  }
}

Eigen::MatrixXd UnpackSymmetric(const Eigen::Ref<const Eigen::VectorXd>& theta, int N) {
  if (theta.size() != FeatureCount(N)) throw std::invalid_argument("UnpackSymmetric: wrong length");
  Eigen::MatrixXd H(N, N);
  Eigen::Index k = 0;
  for (int i = 0; i < N; ++i)
    for (int j = i; j < N; ++j) {
      H(i, j) = theta(k);
      H(j, i) = theta(k);
      ++k;
    }
  return H;
}

Eigen::VectorXd PackSymmetric(const Eigen::Ref<const Eigen::MatrixXd>& H) {
  const int N = static_cast<int>(H.rows());
  Eigen::VectorXd theta(FeatureCount(N));
  Eigen::Index k = 0;
  for (int i = 0; i < N; ++i)
    for (int j = i; j < N; ++j) theta(k++) = 0.5 * (H(i, j) + H(j, i));
  return theta;
}

}  // namespace epinet
