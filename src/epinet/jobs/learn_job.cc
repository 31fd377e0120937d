#include "epinet/jobs/learn_job.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>

#include "epinet/learning/quadratic_features.h"
#include "epinet/backends/factory.h"
#include "epinet/core/format.h"
#include "epinet/core/io.h"
#include "epinet/core/math.h"
#include "epinet/core/version.h"
#include "epinet/setup/config_keys.h"
#include "epinet/known_model/lqr.h"
#include "epinet/learning/strategy.h"

namespace epinet {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// J(W) = E Ω0' P_W Ω0, inf if W is not admissible.
double PolicyCost(const AugmentedSystem& sys, const Problem& pr, const Eigen::MatrixXd& W) {
  if (!W.allFinite() || !IsAdmissible(sys.A, sys.B, W, pr.settings.gamma)) return kInf;
  const Eigen::MatrixXd P = PolicyValue(sys.A, sys.B, pr.cost.Q, pr.cost.R, W, pr.settings.gamma);
  return ExpectedCost(P, pr.D.SecondMoment());
}

// How often a run's discount went down between iterations (discount annealing falling back after
// rollouts cut as grown or fell, or after an inadmissible policy; a retreat of an adaptive step).
int DiscountDrops(const LearnResult& r) {
  int drops = 0;
  for (size_t i = 1; i < r.history.size(); ++i)
    if (r.history[i].gamma < r.history[i - 1].gamma) ++drops;
  return drops;
}

// For a generic model: what a run whose discount was driven down should change.
std::string DropAdvice(const LearnReport& rep, int drops) {
  const Settings& s = rep.problem.settings;
  return Format("the discount was driven down %d time(s): rollouts were cut (grown or fallen) or the policy in use "
                "was inadmissible, a sign that the data left the linear regime or the open loop grows too fast per "
                "period; try a smaller sigma2 (now %g%s) or initial_spread, or a shorter dt (now %g s%s)",
                drops, s.sigma2, s.derived.contains("sigma2") ? ", derived" : ", given", s.dt,
                s.derived.contains("dt") ? ", derived" : ", given");
}

}  // namespace

LearnReport RunLearn(const Settings& s) { return RunLearn(s, *MakeBackend(s)); }

std::vector<IterationMetrics> ComputeIterationMetrics(const Problem& pr, const LearnResult& r) {
  const double gamma = pr.settings.gamma;
  const std::vector<int> units = pr.settings.lesion ? pr.settings.lesion->units : std::vector<int>{};
  struct Ref {
    AugmentedSystem sys;
    DareResult opt;
    double J_star;
  };
  std::map<bool, Ref> refs;
  auto ref = [&](bool lesioned) -> const Ref& {
    auto it = refs.find(lesioned);
    if (it != refs.end()) return it->second;
    Ref rf;
    rf.sys = pr.ReferenceSystem(lesioned ? units : std::vector<int>{});
    rf.opt = DiscountedDare(rf.sys.A, rf.sys.B, pr.cost.Q, pr.cost.R, gamma);
    rf.J_star = ExpectedCost(rf.opt.P, pr.D.SecondMoment());
    return refs.emplace(lesioned, rf).first->second;
  };
  std::vector<IterationMetrics> out;
  for (const IterationRecord& rec : r.history) {
    const Ref& rf = ref(rec.lesioned);
    IterationMetrics m;
    if (rec.W_next.size()) {
      m.W_rel_err = RelErr(rec.W_next, rf.opt.W);
      m.J_ratio = PolicyCost(rf.sys, pr, rec.W_next) / rf.J_star;
    } else {
      m.W_rel_err = kNaN;
      m.J_ratio = kNaN;
    }
    m.H_eval_err = kNaN;
    // H_k is the Q-function at the iteration's own discount (< gamma while annealing).
    const double g_k = rec.gamma > 0 ? rec.gamma : gamma;
    if (rec.H.size() && IsAdmissible(rf.sys.A, rf.sys.B, rec.W, g_k)) {
      const Eigen::MatrixXd P = PolicyValue(rf.sys.A, rf.sys.B, pr.cost.Q, pr.cost.R, rec.W, g_k);
      const Eigen::MatrixXd HW = QFunction(rf.sys.A, rf.sys.B, pr.cost.Q, pr.cost.R, P, g_k);
      m.H_eval_err = RelErr(rec.H, HW);
    }
    out.push_back(m);
  }
  return out;
}

LearnReport RunLearn(const Settings& s, const PlantBackend& backend, const LearnObserver& observer) {
  const auto t0 = std::chrono::steady_clock::now();
  LearnReport rep;
  Rng rng(s.seed);
  rep.problem = BuildProblem(s, rng);
  backend.Prepare(rep.problem);
  const Problem& pr = rep.problem;
  std::unique_ptr<Plant> plant = backend.MakePlant(pr);

  PolicyIterationSettings ps = s.learner();
  ps.fell = backend.FellPredicate(pr);
  if (observer) ps.observer = [&](const IterationRecord& r) { return observer(pr, r); };
  rep.learn = RunStrategy(*plant, pr.cost, pr.D, pr.W0, ps, s.strategy, rng);  // "paper": Algorithm 1
  rep.limits = plant->limit_counts();
  LimitCounts prev;
  for (const IterationRecord& r : rep.learn.history) {
    rep.limits_per_iteration.push_back({r.limits_total.ctrl_clamped - prev.ctrl_clamped,
                                        r.limits_total.joint_limit - prev.joint_limit});
    prev = r.limits_total;
  }
  rep.clamped_actuators = plant->clamped_actuators();
  rep.limited_joints = plant->limited_joints();

  const bool lesioned = s.lesion && rep.learn.lesion_episode >= 0;
  if (lesioned) rep.final_lesion = s.lesion->units;
  rep.metrics = ComputeIterationMetrics(pr, rep.learn);

  const AugmentedSystem ref = pr.ReferenceSystem(rep.final_lesion);
  const DareResult opt = DiscountedDare(ref.A, ref.B, pr.cost.Q, pr.cost.R, s.gamma);
  rep.W_star = opt.W;
  const AugmentedSystem ref_intact = pr.ReferenceSystem();
  rep.W_star_intact = DiscountedDare(ref_intact.A, ref_intact.B, pr.cost.Q, pr.cost.R, s.gamma).W;
  const AugmentedSystem paper = pr.PaperSystem(rep.final_lesion);
  rep.W_star_paper = DiscountedDare(paper.A, paper.B, pr.cost.Q, pr.cost.R, s.gamma).W;

  const Eigen::MatrixXd& W = rep.learn.W;
  rep.W_rel_err = W.allFinite() ? RelErr(W, rep.W_star) : kInf;
  rep.W_rel_err_paper = W.allFinite() ? RelErr(W, rep.W_star_paper) : kInf;
  rep.J_star = ExpectedCost(opt.P, pr.D.SecondMoment());
  rep.J = PolicyCost(ref, pr, W);
  rep.J_ratio = rep.J / rep.J_star;
  rep.rho_closed_loop = W.allFinite() ? SpectralRadius(ref.A + ref.B * W) : kInf;

  plant->SetLesion(rep.final_lesion);
  rep.task = RunTaskCheck(pr, *plant, W);
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

json ProblemJson(const Problem& pr) {
  const Settings& s = pr.settings;
  const AugmentedSystem sys = pr.PaperSystem();
  json prob;
  prob["plant"] = s.plant;
  prob["backend"] = s.backend;
  prob["n"] = s.n;
  prob["m"] = pr.m;
  prob["dt"] = s.dt;
  prob["gamma"] = s.gamma;
  prob["T"] = s.T;
  prob["sigma2"] = s.sigma2;
  prob["seed"] = s.seed;
  prob["p"] = s.feature_count();
  prob["A"] = MatrixToJson(sys.A);
  prob["B"] = MatrixToJson(sys.B);
  prob["Q"] = MatrixToJson(pr.cost.Q);
  prob["R"] = MatrixToJson(pr.cost.R);
  prob["W0"] = MatrixToJson(pr.W0);
  prob["b"] = MatrixToJson(pr.b);
  prob["reference"] = pr.reference_name;
  if (pr.reference_name != "paper_euler") {
    const AugmentedSystem r = pr.ReferenceSystem();
    prob["A_reference"] = MatrixToJson(r.A);
    prob["B_reference"] = MatrixToJson(r.B);
  }
  if (!pr.backend_info.is_null()) prob["mujoco"] = pr.backend_info;
  prob["Omega0_mean"] = std::vector<double>(pr.D.mean.data(), pr.D.mean.data() + pr.D.mean.size());
  prob["Omega0_half_width"] =
      std::vector<double>(pr.D.half_width.data(), pr.D.half_width.data() + pr.D.half_width.size());
  return prob;
}

std::optional<Eigen::MatrixXd> FinalQFunction(const LearnResult& r) {
  for (auto it = r.history.rbegin(); it != r.history.rend(); ++it)
    if (it->H.size() && it->W_next.rows() == r.W.rows() && it->W_next.cols() == r.W.cols() && it->W_next == r.W)
      return it->H;
  return std::nullopt;
}

json LearnResultJson(const LearnReport& rep) {
  const Problem& pr = rep.problem;
  const Settings& s = pr.settings;
  const PlantSpec& plant = pr.plant();
  json res;
  res["version"] = version();
  res["git_commit"] = git_commit();
  res["status"] = ToString(rep.learn.status);
  res["message"] = rep.learn.message;
  res["iterations"] = rep.learn.iterations;
  res["W"] = MatrixToJson(rep.learn.W);
  res["W_star"] = MatrixToJson(rep.W_star);
  res["W_star_paper"] = MatrixToJson(rep.W_star_paper);
  // The learned Q-function whose greedy policy is W (the last one, where the run ended on its
  // greedy step): a Lyapunov candidate V(Ω) = [Ω; WΩ]' H [Ω; WΩ] found without a model
  // (epinet roa, docs/roa.md).
  if (const std::optional<Eigen::MatrixXd> H = FinalQFunction(rep.learn)) res["H"] = MatrixToJson(*H);
  res["W_rel_err"] = rep.W_rel_err;
  res["W_rel_err_paper"] = rep.W_rel_err_paper;
  res["J"] = rep.J;
  res["J_star"] = rep.J_star;
  res["J_ratio"] = rep.J_ratio;
  res["rho_closed_loop"] = rep.rho_closed_loop;
  res["task_success"] = rep.task.success;
  json task = plant.TaskJson(pr, rep.task);
  task["cost"] = rep.task.cost;
  task["diverged"] = rep.task.diverged;
  res["task"] = task;
  if (s.lesion) {
    res["lesion_units"] = s.lesion->units;
    res["lesion_episode"] = rep.learn.lesion_episode;
    res["W_star_intact"] = MatrixToJson(rep.W_star_intact);
  }
  if (plant.holds_operating_point()) {
    const json& op = pr.backend_info["operating_point"];
    res["operating_point"] = {{"qpos", op["qpos"]}, {"qvel", op["qvel"]}, {"ctrl", op["ctrl"]},
                              {"qacc_residual", op["qacc_residual"]}, {"source", op["source"]}};
  }
  if (s.derived.is_object() && !s.derived.empty()) res["derived"] = s.derived;
  if (plant.holds_operating_point()) {
    const int drops = DiscountDrops(rep.learn);
    res["discount_drops"] = drops;
    if (drops > 0) res["advice"] = DropAdvice(rep, drops);
  }
  if (plant.reports_limits()) {
    json lim;
    lim["ctrl_clamped_steps"] = rep.limits.ctrl_clamped;
    lim["joint_limit_steps"] = rep.limits.joint_limit;
    std::vector<int> episodes;
    for (size_t i = 0; i < rep.limits_per_iteration.size(); ++i)
      if (rep.limits_per_iteration[i].ctrl_clamped + rep.limits_per_iteration[i].joint_limit > 0)
        episodes.push_back(rep.learn.history[i].k);
    lim["iterations_with_limits"] = episodes;
    json acts = json::object(), joints = json::object();
    for (const auto& [name, c] : rep.clamped_actuators) acts[name] = c;
    for (const auto& [name, c] : rep.limited_joints) joints[name] = c;
    lim["clamped_actuators"] = acts;
    lim["limited_joints"] = joints;
    res["limits"] = lim;
  }
  res["wall_s"] = rep.wall_s;
  res["learn_s"] = rep.learn.wall_s;
  return res;
}

std::vector<std::pair<std::string, std::string>> LearnOutputFiles(const LearnReport& rep) {
  const Problem& pr = rep.problem;
  const Settings& s = pr.settings;
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back("config.json", SettingsToJson(s).dump(2) + "\n");
  files.emplace_back("problem.json", ProblemJson(pr).dump(2) + "\n");

  const bool limits = pr.plant().reports_limits();
  std::ostringstream csv;
  csv << "k,gamma,samples,W_rel_err,dH_rel,H_eval_err,J_ratio,episode_cost,lesioned,rank,cond_estimate,seconds,solver"
      << (limits ? ",ctrl_clamped,joint_limit\n" : "\n");
  for (size_t i = 0; i < rep.learn.history.size(); ++i) {
    const IterationRecord& r = rep.learn.history[i];
    const IterationMetrics& m = rep.metrics[i];
    csv << r.k << ',' << CsvNumber(r.gamma) << ',' << r.samples << ',' << CsvNumber(m.W_rel_err) << ','
        << CsvNumber(r.dH_rel) << ',' << CsvNumber(m.H_eval_err) << ',' << CsvNumber(m.J_ratio) << ','
        << CsvNumber(r.episode_cost) << ',' << (r.lesioned ? 1 : 0) << ',' << r.rank << ','
        << CsvNumber(r.cond_estimate) << ',' << CsvNumber(r.seconds) << ',' << ToString(r.solver_used);
    if (limits) csv << ',' << rep.limits_per_iteration[i].ctrl_clamped << ',' << rep.limits_per_iteration[i].joint_limit;
    csv << '\n';
  }
  files.emplace_back("iterations.csv", csv.str());
  files.emplace_back("result.json", LearnResultJson(rep).dump(2) + "\n");
  return files;
}

void WriteLearnOutputs(const std::string& dir, const LearnReport& rep) {
  EnsureDirectory(dir);
  for (const auto& [name, text] : LearnOutputFiles(rep)) WriteFileAtomic(dir + "/" + name, text);
}

std::string LearnSummary(const LearnReport& rep) {
  const Settings& s = rep.problem.settings;
  std::ostringstream o;
  o.setf(std::ios::fmtflags(0), std::ios::floatfield);
  o << "epinet learn: " << s.plant << " (" << ToString(s.backend) << "), n = " << s.n << ", T = " << s.T
    << ", gamma = " << s.gamma << ", sigma2 = " << s.sigma2 << ", seed = " << s.seed << ", W0 = " << ToString(s.W0) << "\n";
  o << "  status     " << ToString(rep.learn.status) << " after " << rep.learn.iterations << " episodes ("
    << rep.learn.message << ")\n";
  char buf[256];
  std::snprintf(buf, sizeof buf, "  W_rel_err  %.3e   (|W - W*|_F / |W*|_F, W* of the %s model)\n", rep.W_rel_err,
                rep.problem.reference_name.c_str());
  o << buf;
  std::snprintf(buf, sizeof buf, "  J_ratio    %.12g   (J(W) / J*), closed-loop rho = %.6f\n", rep.J_ratio,
                rep.rho_closed_loop);
  o << buf;
  const PlantSpec& plant = rep.problem.plant();
  o << "  task       " << plant.TaskLine(rep.problem, rep.task) << "\n";
  if (plant.holds_operating_point()) {
    const json& op = rep.problem.backend_info["operating_point"];
    o << "  operating  " << op["source"].get<std::string>() << ", refined to qacc = 0 (max |qacc| "
      << op["qacc_residual"].get<double>() << ", was " << op["given_qacc_residual"].get<double>() << ")\n";
  }
  if (s.derived.is_object())
    for (const auto& [key, d] : s.derived.items()) {
      o << "  derived    " << key << " = ";
      if (d["value"].is_array()) {
        std::string names;
        for (const auto& v : d["value"]) names += (names.empty() ? "" : ", ") + v.get<std::string>();
        o << "[" << names << "]";
      } else {
        o << d["value"].get<double>();
      }
      o << ": " << d["reason"].get<std::string>() << "\n";
    }
  if (plant.holds_operating_point() && DiscountDrops(rep.learn) > 0)
    o << "  ADVICE     " << DropAdvice(rep, DiscountDrops(rep.learn)) << "\n";
  if (rep.problem.backend_info.contains("unmapped_joints")) {
    const json& unmapped = rep.problem.backend_info["unmapped_joints"];
    if (!unmapped.empty()) {
      std::string names;
      for (const auto& n : unmapped) names += (names.empty() ? "" : ", ") + n.get<std::string>();
      o << "  WARNING    joints not in the state (simulated, not observed): " << names << "\n";
    }
  }
  if (plant.reports_limits()) {
    if (rep.limits.ctrl_clamped + rep.limits.joint_limit > 0) {
      std::string names;
      for (const auto& [name, c] : rep.clamped_actuators) names += (names.empty() ? "" : ", ") + name + " clamped " + std::to_string(c);
      for (const auto& [name, c] : rep.limited_joints) names += (names.empty() ? "" : ", ") + name + " at its limit " + std::to_string(c);
      o << "  LIMITS     " << rep.limits.ctrl_clamped << " learning steps with a clamped control, "
        << rep.limits.joint_limit << " with a joint/tendon limit (" << names
        << " steps): those data are not from the linear model W* refers to; shrink initial_spread/sigma2\n";
    } else {
      o << "  limits     none hit while learning (no control clamped, no joint or tendon limit active)\n";
    }
  }
  std::snprintf(buf, sizeof buf, "  time       %.4f s learning, %.4f s in all\n", rep.learn.wall_s, rep.wall_s);
  o << buf;
  return o.str();
}

std::string LearnFailure(const LearnReport& rep) {
  std::string why;
  if (rep.learn.status != LearnStatus::kConverged)
    why = std::string("status ") + ToString(rep.learn.status) + " after " + std::to_string(rep.learn.iterations) +
          " episodes";
  if (!rep.task.success) why += (why.empty() ? "" : "; ") + std::string("task failed");
  return why;
}

}  // namespace epinet
