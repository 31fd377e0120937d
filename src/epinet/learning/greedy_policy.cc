#include "epinet/learning/greedy_policy.h"

#include <stdexcept>

namespace epinet {

Eigen::MatrixXd GreedyPolicy(const Eigen::Ref<const Eigen::MatrixXd>& H, int n) {
  if (H.rows() != H.cols()) throw std::invalid_argument("GreedyPolicy: H must be square");
  const Eigen::Index N = H.rows(), ns = N - n;
  if (n <= 0 || ns <= 0) throw std::invalid_argument("GreedyPolicy: bad input dimension");
  Eigen::LLT<Eigen::MatrixXd> llt(H.bottomRightCorner(n, n));
  if (llt.info() != Eigen::Success)
    throw std::domain_error("the Q-function's H22 block is not positive definite");
  return -llt.solve(H.bottomLeftCorner(n, ns));
}

}  // namespace epinet
