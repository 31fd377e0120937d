#include "epinet/plants/problem.h"

#include "epinet/core/closed_loop.h"
#include "epinet/known_model/lqr.h"
#include "epinet/models/linear_plant.h"
#include "epinet/plants/registry.h"

namespace epinet {

AugmentedSystem Problem::PaperSystem(const std::vector<int>& lesion) const {
  return Augment(paper, b, settings.dt, lesion);
}

AugmentedSystem Problem::ReferenceSystem(const std::vector<int>& lesion) const {
  return Augment(reference, b, settings.dt, lesion);
}

Eigen::MatrixXd DrawReadout(int a, int n, Rng& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::MatrixXd b(a, n);
  for (int i = 0; i < a; ++i)
    for (int j = 0; j < n; ++j) b(i, j) = unit(rng);
  return b;
}

Problem BuildProblem(const Settings& s, Rng& rng) {
  Problem pr;
  pr.settings = s;
  pr.spec = &FindPlant(s.plant);
  pr.n = s.n;
  pr.m = s.m();
  pr.spec->BuildModel(s, pr);
  pr.b = DrawReadout(pr.continuous.a(), s.n, rng);
  pr.paper = DiscretizeEuler(pr.continuous, s.dt);
  pr.reference = pr.paper;
  if (pr.spec->builds_W0_with_problem()) BuildInitialPolicy(pr);
  return pr;
}

void BuildInitialPolicy(Problem& pr) {
  const Settings& s = pr.settings;
  try {
    switch (s.W0) {
      case InitialPolicy::kZero:
        pr.W0 = Eigen::MatrixXd::Zero(s.n, s.state_dim());
        break;
      case InitialPolicy::kNominal: {
        std::optional<Eigen::MatrixXd> W = pr.plant().NominalW0(pr);
        if (!W) throw ConfigError(std::string("W0 \"nominal\" is not defined for plant \"") + s.plant + "\"");
        pr.W0 = std::move(*W);
        break;
      }
      case InitialPolicy::kPaper: {
        const AugmentedSystem sys = pr.PaperSystem();
        pr.W0 = DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, s.gamma).W;
        break;
      }
      case InitialPolicy::kMatrix:
        pr.W0 = s.W0_matrix;
        break;
    }
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("cannot build W0 \"") + ToString(s.W0) + "\": " + e.what());
  }
}

Eigen::VectorXd TaskInitialState(const Problem& pr, std::optional<double> amplitude) {
  return pr.plant().TaskStart(pr, amplitude.value_or(pr.plant().task_amplitude()));
}

TaskOutcome RunTaskEpisode(const Problem& pr, Plant& plant, const Eigen::MatrixXd& W, const Eigen::VectorXd& Omega0,
                           int steps) {
  TaskOutcome out;
  out.trajectory.reserve(static_cast<size_t>(steps) + 1);
  ClosedLoopOptions o;
  o.steps = steps;
  o.cost = &pr.cost;
  o.divergence_bound = pr.settings.divergence_bound;
  o.observe = [&](int, const Eigen::VectorXd& Omega) { out.trajectory.push_back(Omega); };
  const ClosedLoopResult r = RunClosedLoop(plant, W, Omega0, o);
  out.cost = r.cost;
  out.diverged = r.diverged;
  return out;
}

TaskOutcome RunTaskCheck(const Problem& pr, Plant& plant, const Eigen::MatrixXd& W, std::optional<double> amplitude) {
  return pr.plant().RunTaskCheck(pr, plant, W, amplitude);
}

std::unique_ptr<Plant> MakeLinearPlant(const Problem& pr) {
  return std::make_unique<LinearPlant>(pr.paper, pr.b, pr.settings.dt);
}

}  // namespace epinet
