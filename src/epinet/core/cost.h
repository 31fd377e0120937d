// The quadratic stage cost of the augmented plant (paper §II; docs/method.md §1):
//   c_t = Ω_t' Q Ω_t + u_t' R u_t   (no ½: it would cancel in the greedy step and must not
//   appear in the regression target).
#pragma once

#include <Eigen/Dense>

namespace epinet {

struct CostWeights {
  Eigen::MatrixXd Q;  // n' × n'
  Eigen::MatrixXd R;  // n × n
};

}  // namespace epinet
