#include "epinet/learning/learn_result.h"

namespace epinet {

const char* ToString(LearnStatus s) {
  switch (s) {
    case LearnStatus::kConverged: return "converged";
    case LearnStatus::kMaxIter: return "max_iter";
    case LearnStatus::kDiverged: return "diverged";
    case LearnStatus::kRankDeficient: return "rank_deficient";
    case LearnStatus::kFell: return "fell";
  }
  return "unknown";
}

}  // namespace epinet
