#include "epinet/learning/strategy.h"

#include <stdexcept>

#include "epinet/learning/discount_annealing.h"
#include "epinet/learning/policy_iteration.h"
#include "epinet/learning/sample_reuse.h"

namespace epinet {
namespace {

using Runner = LearnResult (*)(Plant&, const CostWeights&, const InitialStateDistribution&, const Eigen::MatrixXd&,
                               const PolicyIterationSettings&, const StrategySettings&, Rng&);

LearnResult RunPaper(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                     const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps, const StrategySettings& st,
                     Rng& rng) {
  if (!st.recover_enabled()) return RunPolicyIteration(plant, cost, D, W0, ps, rng);
  return RunDiscountAnnealing(plant, cost, D, W0, ps, st.anneal, true, /*start_at_target=*/true, rng);
}

LearnResult RunAnneal(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                      const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps, const StrategySettings& st,
                      Rng& rng) {
  return RunDiscountAnnealing(plant, cost, D, W0, ps, st.anneal, st.recover_enabled(), /*start_at_target=*/false,
                              rng);
}

LearnResult RunReuse(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                     const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps, const StrategySettings& st,
                     Rng& rng) {
  if (st.recover_enabled()) throw std::invalid_argument("strategy \"reuse\" does not offer recovery (use \"anneal\")");
  return RunSampleReuse(plant, cost, D, W0, ps, st.reuse, rng);
}

// The registry: the one place that knows every strategy, its name and its entry point.
struct Entry {
  Strategy kind;
  const char* name;
  Runner run;
};
constexpr Entry kStrategies[] = {
    {Strategy::kPaper, "paper", RunPaper},
    {Strategy::kAnneal, "anneal", RunAnneal},
    {Strategy::kReuse, "reuse", RunReuse},
};

const Entry& Find(Strategy s) {
  for (const Entry& e : kStrategies)
    if (e.kind == s) return e;
  throw std::invalid_argument("unknown strategy");
}

}  // namespace

const char* ToString(Strategy s) { return Find(s).name; }

Strategy ParseStrategy(const std::string& name) {
  std::string known;
  for (const Entry& e : kStrategies) {
    if (name == e.name) return e.kind;
    known += (known.empty() ? "" : ", ") + std::string(e.name);
  }
  throw std::invalid_argument("unknown strategy \"" + name + "\" (expected one of " + known + ")");
}

LearnResult RunStrategy(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                        const Eigen::MatrixXd& W0, const PolicyIterationSettings& ps, const StrategySettings& st,
                        Rng& rng) {
  return Find(st.kind).run(plant, cost, D, W0, ps, st, rng);
}

}  // namespace epinet
