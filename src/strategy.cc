#include "strategy.h"

#include <stdexcept>

#include "discount_annealing.h"
#include "sample_reuse.h"

namespace epinet {

const char* ToString(Strategy s) {
  switch (s) {
    case Strategy::kPaper: return "paper";
    case Strategy::kAnneal: return "anneal";
    case Strategy::kReuse: return "reuse";
  }
  return "unknown";
}

Strategy ParseStrategy(const std::string& name) {
  if (name == "paper") return Strategy::kPaper;
  if (name == "anneal") return Strategy::kAnneal;
  if (name == "reuse") return Strategy::kReuse;
  throw std::invalid_argument("unknown strategy \"" + name + "\" (expected paper, anneal or reuse)");
}

LearnResult RunStrategy(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                        const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps,
                        const StrategySettings& st, Rng& rng) {
  const bool recover = st.recover_enabled();
  switch (st.kind) {
    case Strategy::kPaper:
      if (!recover) return RunPolicyIteration(plant, cost, D, W0, ps, rng);
      return RunDiscountAnnealing(plant, cost, D, W0, ps, st.anneal, true, /*start_at_target=*/true, rng);
    case Strategy::kAnneal:
      return RunDiscountAnnealing(plant, cost, D, W0, ps, st.anneal, recover, /*start_at_target=*/false, rng);
    case Strategy::kReuse:
      if (recover) throw std::invalid_argument("strategy \"reuse\" does not offer recovery (use \"anneal\")");
      return RunSampleReuse(plant, cost, D, W0, ps, st.reuse, rng);
  }
  throw std::invalid_argument("unknown strategy");
}

}  // namespace epinet
