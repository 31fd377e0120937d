#include "epinet/learning/learn_result.h"

#include <stdexcept>
#include <string>

namespace epinet {

const char* ToString(LearnStatus s) {
  switch (s) {
    case LearnStatus::kConverged: return "converged";
    case LearnStatus::kMaxIter: return "max_iter";
    case LearnStatus::kDiverged: return "diverged";
    case LearnStatus::kRankDeficient: return "rank_deficient";
    case LearnStatus::kFell: return "fell";
    case LearnStatus::kStopped: return "stopped";
  }
  return "unknown";
}

void CheckLearnerInputs(const Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                        const Eigen::MatrixXd& W0, const PolicyIterationSettings& s) {
  const int ns = plant.state_dim(), n = plant.input_dim();
  if (W0.rows() != n || W0.cols() != ns)
    throw std::invalid_argument("W0 has shape " + std::to_string(W0.rows()) + "×" + std::to_string(W0.cols()) +
                                ", expected " + std::to_string(n) + "×" + std::to_string(ns));
  if (cost.Q.rows() != ns || cost.Q.cols() != ns || cost.R.rows() != n || cost.R.cols() != n)
    throw std::invalid_argument("cost weights do not match the plant's dimensions");
  if (D.mean.size() != ns || D.half_width.size() != ns)
    throw std::invalid_argument("initial-state distribution does not match the plant");
  if (s.T < 1 || s.max_iter < 1) throw std::invalid_argument("T and max_iter must be positive");
}

}  // namespace epinet
