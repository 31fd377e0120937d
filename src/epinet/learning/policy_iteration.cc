#include "epinet/learning/policy_iteration.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "epinet/learning/quadratic_features.h"
#include "epinet/learning/greedy_policy.h"

namespace epinet {

void CollectEpisode(Plant& plant, const CostWeights& cost, const InitialStateDistribution& D,
                    const Eigen::MatrixXd& W, const PolicyIterationSettings& s, Rng& rng,
                    EpisodeData& data) {
  const int ns = plant.state_dim(), n = plant.input_dim(), N = ns + n;
  const int p = FeatureCount(N);
  data.Phi.resize(s.T, p);  // Φ: T × p
  data.y.resize(s.T);
  data.cost = 0.0;
  data.steps = 0;
  data.status = LearnStatus::kConverged;
  data.message.clear();

  std::normal_distribution<double> noise(0.0, std::sqrt(s.sigma2));
  Eigen::VectorXd Omega = D.Sample(rng);
  plant.Reset(Omega);
  Eigen::VectorXd z(N), z_next(N), u(n), row(p);
  for (int t = 0; t < s.T; ++t) {
    u.noalias() = W * Omega;
    for (int i = 0; i < n; ++i) u(i) += noise(rng);
    const double c = Omega.dot(cost.Q * Omega) + u.dot(cost.R * u);
    z << Omega, u;
    const Eigen::VectorXd& next = plant.Step(u);
    const double norm = next.norm();
    if (!std::isfinite(norm) || norm > s.divergence_bound) {
      data.status = LearnStatus::kDiverged;
      std::ostringstream msg;
      msg << "state norm " << norm << " exceeded the bound " << s.divergence_bound << " at step " << t;
      data.message = msg.str();
      return;
    }
    if (s.fell && s.fell(next)) {
      data.status = LearnStatus::kFell;
      data.message = "the task failed (fell) at step " + std::to_string(t);
      return;
    }
    z_next.head(ns) = next;
    z_next.tail(n).noalias() = W * next;  // the policy's action, without exploration noise
    BellmanFeatures(z, z_next, s.gamma, row);
    data.Phi.row(t) = row.transpose();
    data.y(t) = c;
    data.cost += c;
    Omega = next;
    data.steps = t + 1;
  }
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
    const LstsqResult ls = SolveLeastSquares(data.Phi, data.y, s.solver);
    IterationRecord rec;
    rec.k = k;
    rec.gamma = s.gamma;
    rec.samples = data.steps;
    rec.W = W;
    rec.episode_cost = data.cost;
    rec.lesioned = lesion_applied && s.lesion.has_value();
    rec.rank = ls.rank;
    rec.cond_estimate = ls.cond_estimate;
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
