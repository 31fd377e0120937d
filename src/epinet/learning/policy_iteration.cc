#include "epinet/learning/policy_iteration.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "epinet/learning/quadratic_features.h"
#include "epinet/learning/greedy_policy.h"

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
    const double norm = next.norm();
    if (!std::isfinite(norm) || norm > s.divergence_bound) {
      data.status = LearnStatus::kDiverged;
      std::ostringstream msg;
      msg << "state norm " << norm << " exceeded the bound " << s.divergence_bound << " at step " << t;
      data.message = msg.str();
      break;
    }
    if (s.fell && s.fell(next)) {
      data.status = LearnStatus::kFell;
      data.message = "the task failed (fell) at step " + std::to_string(t);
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
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  const int ns = plant.state_dim(), n = plant.input_dim(), N = ns + n;
  CheckLearnerInputs(plant, cost, D, W0, s);

  LearnResult result;
  Eigen::MatrixXd W = W0, H_prev;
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
  bool lesion_applied = !s.lesion.has_value();
  plant.SetLesion({});
  result.status = LearnStatus::kMaxIter;
  result.message = "reached max_iter without meeting the stop rule";

  for (int k = 0; k < s.max_iter; ++k) {
    const auto t0 = Clock::now();
    if (!lesion_applied && !s.lesion->after_convergence && k >= s.lesion->at_episode) {
      plant.SetLesion(s.lesion->units);
      lesion_applied = true;
      result.lesion_episode = k;
    }
    CollectEpisode(plant, cost, D, W, s, rng, data);
    result.iterations = k + 1;
    if (data.status != LearnStatus::kConverged) {
      result.status = data.status;
      result.message = "episode " + std::to_string(k) + ": " + data.message;
      break;
    }
    const LstsqResult& ls = lstsq.Solve(data.Phi, data.y, s.solver);
    IterationRecord rec;
    rec.k = k;
    rec.gamma = s.gamma;
    rec.samples = data.steps;
    rec.W = W;
    rec.episode_cost = data.cost;
    rec.lesioned = lesion_applied && s.lesion.has_value();
    rec.rank = ls.rank;
    rec.cond_estimate = ls.cond_estimate;
    rec.solver_used = ls.used;
    if (!ls.full_rank) {
      result.status = LearnStatus::kRankDeficient;
      result.message = "episode " + std::to_string(k) + ": the regression has rank " +
                       std::to_string(ls.rank) + " < p = " + std::to_string(FeatureCount(N)) +
                       " (T = " + std::to_string(s.T) + ")";
      rec.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
      rec.limits_total = plant.limit_counts();
      result.history.push_back(std::move(rec));
      break;
    }
    rec.H = UnpackSymmetric(ls.theta, N);
    try {
      rec.W_next = GreedyPolicy(rec.H, n);
    } catch (const std::domain_error& e) {
      result.status = LearnStatus::kDiverged;
      result.message = "episode " + std::to_string(k) + ": " + e.what();
      rec.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
      rec.limits_total = plant.limit_counts();
      result.history.push_back(std::move(rec));
      break;
    }
    rec.dH_rel = H_prev.size() ? (rec.H - H_prev).norm() / rec.H.norm()
                               : std::numeric_limits<double>::quiet_NaN();
    W = rec.W_next;
    H_prev = rec.H;
    rec.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    const bool stop = rec.dH_rel <= s.tol;
    rec.limits_total = plant.limit_counts();
      result.history.push_back(std::move(rec));
    if (stop) {
      if (!lesion_applied && s.lesion->after_convergence) {
        plant.SetLesion(s.lesion->units);
        lesion_applied = true;
        result.lesion_episode = k + 1;
        continue;
      }
      if (lesion_applied) {
        result.status = LearnStatus::kConverged;
        result.message = "met the stop rule after " + std::to_string(k + 1) + " episodes";
        break;
      }
    }
  }
  result.W = W;
  result.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  return result;
}

}  // namespace epinet
