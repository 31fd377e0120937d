// `epinet learn`: build the problem, run the learner on the chosen backend, compare with the
// known-model optimum, and write config.json, problem.json, iterations.csv, result.json.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "epinet/backends/backend.h"
#include "epinet/learning/learn_result.h"
#include "epinet/plants/problem.h"

namespace epinet {

// Known-model view of one iteration (against the reference map of the plant as it was then).
struct IterationMetrics {
  double W_rel_err = 0.0;   // ‖W_{k+1} − W*‖_F / ‖W*‖_F
  double H_eval_err = 0.0;  // ‖H_k − H_{W_k}‖_F / ‖H_{W_k}‖_F (NaN if W_k is not admissible)
  double J_ratio = 0.0;     // J(W_{k+1}) / J* (inf if W_{k+1} is not admissible)
};

struct LearnReport {
  Problem problem;
  LearnResult learn;
  std::vector<IterationMetrics> metrics;
  std::vector<int> final_lesion;  // units lesioned at the end of the run
  Eigen::MatrixXd W_star;         // optimum of the reference map, lesioned as at the end
  Eigen::MatrixXd W_star_intact;  // optimum of the intact reference map
  Eigen::MatrixXd W_star_paper;   // optimum of the paper's Euler model (lesioned as at the end)
  double W_rel_err = 0.0;
  double W_rel_err_paper = 0.0;
  double J = 0.0, J_star = 0.0, J_ratio = 0.0;
  double rho_closed_loop = 0.0;   // ρ(A + B W) on the reference map
  TaskOutcome task;
  double wall_s = 0.0;
  // Limit activity during learning (MuJoCo): control steps with a clamped control / an active
  // joint or tendon limit, per iteration (from IterationRecord::limits_total) and named.
  LimitCounts limits;
  std::vector<LimitCounts> limits_per_iteration;
  std::vector<std::pair<std::string, long>> clamped_actuators, limited_joints;
};


// Called with the problem and each iteration's record as the learner goes
// (PolicyIterationSettings::observer); returning false stops the run (status "stopped").
using LearnObserver = std::function<bool(const Problem&, const IterationRecord&)>;

// Runs the learner on `backend` (already loaded, e.g. shared by several runs of one model).
// @throws ConfigError on bad settings.
LearnReport RunLearn(const Settings& resolved, const PlantBackend& backend, const LearnObserver& observer = {});
// RunLearn on the settings' own backend (MakeBackend).  @throws ConfigError as MakeBackend does.
LearnReport RunLearn(const Settings& resolved);

// Known-model metrics of a learner run on `problem` (W* per lesion state, H_W, J ratios).
std::vector<IterationMetrics> ComputeIterationMetrics(const Problem& problem, const LearnResult& r);

// problem.json: the problem as learned (plant, sizes, A, B, Q, R, W0, b, the reference, the
// initial-state distribution and, for MuJoCo, the backend's information).
nlohmann::json ProblemJson(const Problem& problem);

// The learned Q-function whose greedy policy is the run's final W (the last iteration whose
// W_{k+1} is W); nullopt where the run did not end on a greedy step (it diverged or fell).
std::optional<Eigen::MatrixXd> FinalQFunction(const LearnResult& r);

// result.json: status, W, W*, errors, J, the task check, H (FinalQFunction) and, for a generic
// MJCF plant, the operating point and limit activity. Python's LearnResult.to_dict() is built from it.
nlohmann::json LearnResultJson(const LearnReport& report);

// The four output files' names and contents, in the order they are written.
std::vector<std::pair<std::string, std::string>> LearnOutputFiles(const LearnReport& report);
// Writes the four output files into `dir` (created if needed), each atomically.
void WriteLearnOutputs(const std::string& dir, const LearnReport& report);

// A few human-readable lines for stdout.
std::string LearnSummary(const LearnReport& report);

// Why a finished run did not succeed — it ended other than converged ("status max_iter after 50
// episodes") and/or its noise-free task check failed ("task failed") — or "" when it did. A
// lesioned run counts as the others: it succeeds when the lesioned network converges.
std::string LearnFailure(const LearnReport& report);

}  // namespace epinet
