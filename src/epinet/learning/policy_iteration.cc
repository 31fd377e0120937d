#include "epinet/learning/policy_iteration.h"

#include <cmath>
#include <string>
#include <utility>

#include "epinet/learning/learner_loop.h"
#include "epinet/learning/quadratic_features.h"

namespace epinet {

namespace {

// Φ_t = φ(z_t) − γ φ(z'_t) for t < steps, built column by column (contiguous writes into the
// column-major T × p matrix) with the arithmetic of BellmanFeatures, so Φ is bit for bit the
// matrix of its rows.
void AssembleBellmanFeatures(const Eigen::MatrixXd& Z, const Eigen::MatrixXd& Zn, double gamma, int steps,
                             Eigen::MatrixXd& Phi) {
  const Eigen::Index N = Z.cols();
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < N; ++i) {
    const double* zi = Z.col(i).data();
    const double* wi = Zn.col(i).data();
    double* out = Phi.col(k++).data();
    for (int t = 0; t < steps; ++t) {
      const double gwi = gamma * wi[t];
      out[t] = zi[t] * zi[t] - gwi * wi[t];
    }
    for (Eigen::Index j = i + 1; j < N; ++j) {
      const double* zj = Z.col(j).data();
      const double* wj = Zn.col(j).data();
      out = Phi.col(k++).data();
      for (int t = 0; t < steps; ++t) {
        const double two_zi = 2.0 * zi[t], two_gwi = 2.0 * (gamma * wi[t]);
        out[t] = two_zi * zj[t] - two_gwi * wj[t];
      }
    }
  }
}

}  // namespace

void CollectEpisode(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                    const Eigen::MatrixXd& W, const PolicyIterationSettings& s, Rng& rng,
                    EpisodeData& data) {
  const int ns = plant.state_dim(), n = plant.input_dim(), N = ns + n;
  const int p = FeatureCount(N);
  data.Phi.resize(s.T, p);  // Φ: T × p
  data.y.resize(s.T);
  data.Z.resize(s.T, N);
  data.Z_next.resize(s.T, N);
  data.cost = 0.0;
  data.steps = 0;
  data.status = LearnStatus::kConverged;
  data.message.clear();

  std::normal_distribution<double> noise(0.0, std::sqrt(s.sigma2));
  Eigen::VectorXd Omega = D.Sample(rng);
  plant.Reset(Omega);
  Eigen::VectorXd u(n), u_next(n);
  for (int t = 0; t < s.T; ++t) {
    u.noalias() = W * Omega;
    for (int i = 0; i < n; ++i) u(i) += noise(rng);
    const double c = Omega.dot(cost.Q * Omega) + u.dot(cost.R * u);
    data.Z.row(t).head(ns) = Omega.transpose();
    data.Z.row(t).tail(n) = u.transpose();
    const Eigen::VectorXd& next = plant.Step(u);
    const StateCheck check = CheckState(next, s.divergence_bound, s.fell);
    if (check.cut != StateCut::kNone) {
      data.status = check.cut == StateCut::kFell ? LearnStatus::kFell : LearnStatus::kDiverged;
      data.message = DescribeCut(check, s.divergence_bound) + " at step " + std::to_string(t);
      break;
    }
    data.Z_next.row(t).head(ns) = next.transpose();
    u_next.noalias() = W * next;  // the policy's action, without exploration noise
    data.Z_next.row(t).tail(n) = u_next.transpose();
    data.y(t) = c;
    data.cost += c;
    Omega = next;
    data.steps = t + 1;
  }
  AssembleBellmanFeatures(data.Z, data.Z_next, s.gamma, data.steps, data.Phi);
}

LearnResult RunPolicyIteration(Plant& plant, const CostWeights& cost,
                               const InitialStateDistribution& D, const Eigen::MatrixXd& W0,
                               const PolicyIterationSettings& s, Rng& rng) {
  const int ns = plant.state_dim(), n = plant.input_dim(), N = ns + n;
  CheckLearnerInputs(plant, cost, D, W0, s);

  Eigen::MatrixXd W = W0;
  EpisodeData data;
  // One workspace for the whole run: after Reserve no solve allocates O(Tp) or O(p²) storage.
  LeastSquares lstsq;
  lstsq.Reserve(s.T, FeatureCount(N), s.solver);
  // Touched once here, not in the first episode (Z and Z_next are written row by row: a first
  // touch there faults a page every few rows).
  data.Phi.setZero(s.T, FeatureCount(N));
  data.y.setZero(s.T);
  data.Z.setZero(s.T, N);
  data.Z_next.setZero(s.T, N);
  LearnerLoop loop(plant, s, "reached max_iter without meeting the stop rule");

  for (int k = 0; k < s.max_iter && !loop.stopped(); ++k) {
    loop.Begin(k);
    CollectEpisode(plant, cost, D, W, s, rng, data);
    IterationRecord rec = loop.Record(s.gamma, W);
    const std::string where = "episode " + std::to_string(k) + ": ";
    if (data.status != LearnStatus::kConverged) {
      loop.End(data.status, where + data.message);  // a cut episode leaves no record
      break;
    }
    rec.samples = data.steps;
    rec.episode_cost = data.cost;
    const LstsqResult& ls = lstsq.Solve(data.Phi, data.y, s.solver);
    RecordRegression(rec, ls);
    if (!ls.full_rank) {
      loop.Fail(std::move(rec), LearnStatus::kRankDeficient,
                where + "the regression has rank " + std::to_string(ls.rank) + " < p = " +
                    std::to_string(FeatureCount(N)) + " (T = " + std::to_string(s.T) + ")");
      break;
    }
    rec.H = UnpackSymmetric(ls.theta, N);
    if (!loop.Improve(rec, where)) break;
    W = rec.W_next;
    if (loop.Keep(std::move(rec)) == LoopStep::kConverged) {
      loop.End(LearnStatus::kConverged, "met the stop rule after " + std::to_string(k + 1) + " episodes");
      break;
    }
  }
  return loop.Finish(W);
}

}  // namespace epinet
