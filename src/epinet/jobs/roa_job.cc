#include "epinet/jobs/roa_job.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <memory>
#include <sstream>

#include "epinet/backends/mujoco_backend.h"
#include "epinet/core/closed_loop.h"
#include "epinet/core/error.h"
#include "epinet/core/format.h"
#include "epinet/core/hash.h"
#include "epinet/core/io.h"
#include "epinet/core/math.h"
#include "epinet/core/subprocess.h"
#include "epinet/core/thread_team.h"
#include "epinet/known_model/lqr.h"
#include "epinet/models/linear_plant.h"
#include "epinet/plants/problem.h"
#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxPoints = 401;       // per axis
constexpr int kMaxSamples = 1000000;  // per certificate

// A problem on MuJoCo: its backend (model, mapping, linearisation) and the problem built on it.
struct Subject {
  Settings s;
  std::unique_ptr<MujocoBackend> backend;
  Problem pr;
};

std::unique_ptr<Subject> MakeSubject(const Settings& s, const Eigen::MatrixXd* b = nullptr) {
  auto out = std::make_unique<Subject>();
  out->s = s;
  out->backend = std::make_unique<MujocoBackend>(s);
  Rng rng(s.seed);
  out->pr = BuildProblem(s, rng);
  if (b) out->pr.b = *b;
  out->backend->Prepare(out->pr);
  return out;
}

bool IsHinge(const Subject& sub, int joint) {
  return sub.backend->model()->jnt_type[sub.backend->mapping().joints[joint]] == mjJNT_HINGE;
}

// The least stable mode of the continuous open loop A_c: its rate |λ| (clamped to [1, 10] 1/s)
// and the mapped joint whose position dominates it.
std::pair<double, int> LeastStableMode(const Subject& sub) {
  const Eigen::MatrixXd& Ac = sub.backend->linearization().continuous.Ac;
  const int m = sub.backend->mapping().m();
  Eigen::EigenSolver<Eigen::MatrixXd> es(Ac);
  int best = 0;
  for (int i = 1; i < es.eigenvalues().size(); ++i)
    if (es.eigenvalues()(i).real() > es.eigenvalues()(best).real() + 1e-12) best = i;
  const Eigen::VectorXcd v = es.eigenvectors().col(best);
  int joint = 0;
  for (int j = 1; j < m; ++j)
    if (std::abs(v(j)) > std::abs(v(joint)) * (1 + 1e-9)) joint = j;
  const double rate = std::clamp(std::abs(es.eigenvalues()(best)), 1.0, 10.0);
  return {rate, joint};
}

RoaAxis ParseAxis(const std::string& text, const Subject& sub) {
  const JointMapping& map = sub.backend->mapping();
  const size_t colon = text.find(':');
  const std::string kind = colon == std::string::npos ? "" : text.substr(0, colon);
  const std::string joint = colon == std::string::npos ? "" : text.substr(colon + 1);
  if (kind != "qpos" && kind != "qvel")
    throw ConfigError("--axes \"" + text + "\": an axis is qpos:JOINT or qvel:JOINT");
  int j = -1;
  for (int i = 0; i < map.m(); ++i)
    if (map.joint_names[i] == joint) j = i;
  if (j < 0 && joint.size() > 1 && joint[0] == '#' && joint.find_first_not_of("0123456789", 1) == std::string::npos &&
      joint.size() < 8) {
    const int k = std::stoi(joint.substr(1));
    for (int i = 0; i < map.m(); ++i)
      if (map.joints[i] == k) j = i;
  }
  if (j < 0) {
    std::string names;
    for (const std::string& n : map.joint_names) names += (names.empty() ? "" : ", ") + n;
    throw ConfigError("--axes \"" + text + "\": \"" + joint + "\" is not a mapped joint (mapped: " + names + ")");
  }
  RoaAxis a;
  a.name = kind + ":" + map.joint_names[j];
  a.index = kind == "qpos" ? j : map.m() + j;
  const bool hinge = IsHinge(sub, j);
  a.unit = std::string(hinge ? "deg" : "m") + (kind == "qvel" ? "/s" : "");
  a.scale = hinge ? kDeg : 1.0;
  return a;
}

RoaAxis AxisOf(int index, const Subject& sub) {
  const int m = sub.backend->mapping().m();
  return ParseAxis(std::string(index < m ? "qpos:" : "qvel:") + sub.backend->mapping().joint_names[index % m], sub);
}

// The default half range of an axis (display units): a hinge ±min(60, fall_angle) deg, a slide
// ±0.5 m; a velocity that times the rate of the least stable mode.
double DefaultHalf(const RoaAxis& a, const Subject& sub, double rate) {
  const int m = sub.backend->mapping().m();
  const int j = a.index % m;
  const double pos = IsHinge(sub, j) ? std::min(60.0, sub.s.fall_angle_deg) : 0.5;
  return a.index < m ? pos : pos * rate;
}

void SetRange(RoaAxis& a, const std::optional<std::pair<double, double>>& given, double half,
              const char* flag) {
  if (given) {
    if (!std::isfinite(given->first) || !std::isfinite(given->second) || !(given->first < given->second))
      throw ConfigError(std::string(flag) + " needs LO,HI with LO < HI, both finite");
    a.lo = given->first;
    a.hi = given->second;
  } else {
    a.lo = -half;
    a.hi = half;
  }
}

struct EpisodeOut;
struct Lyapunov {
  const Eigen::MatrixXd* P;
  double floor;  // violations at V below it are MuJoCo's rounding, not the dynamics
};
EpisodeOut RunPoint(Plant& plant, const struct Subject& sub, const Eigen::MatrixXd& W, const Eigen::VectorXd& Omega0,
                    int steps, const std::vector<Lyapunov>& Ps = {});
double ProbeHalfRange(const RoaAxis& x, const Subject& sub);

Settings ResolveStudy(const Config& base) {
  Config c = base;
  c.values.backend = BackendKind::kMujoco;
  return Resolve(c);
}

std::pair<RoaAxis, RoaAxis> AxesFor(const Subject& sub, const RoaSettings& g) {
  if (g.points < 3 || g.points > kMaxPoints)
    throw ConfigError("--points must lie in [3, " + std::to_string(kMaxPoints) + "]");
  if (g.samples < 0 || g.samples > kMaxSamples)
    throw ConfigError("--samples must lie in [0, " + std::to_string(kMaxSamples) + "]");
  const PlantSpec& spec = sub.pr.plant();
  const auto [rate, joint] = LeastStableMode(sub);
  RoaAxis x, y;
  double xh = 0, yh = 0;
  if (!g.axes.empty()) {
    if (g.axes.size() != 2) throw ConfigError("--axes takes two axes, e.g. qpos:hinge,qvel:hinge");
    x = ParseAxis(g.axes[0], sub);
    y = ParseAxis(g.axes[1], sub);
    if (x.index == y.index) throw ConfigError("--axes names " + x.name + " twice");
  } else if (const std::optional<RoaSlice> d = spec.DefaultRoaSlice(sub.s)) {
    x = AxisOf(d->x, sub);
    y = AxisOf(d->y, sub);
    xh = d->x_half;
    yh = d->y_half;
  } else {
    const int m = sub.backend->mapping().m();
    x = AxisOf(joint, sub);
    y = AxisOf(m + joint, sub);
    if (!g.x_range) {
      xh = ProbeHalfRange(x, sub);
      yh = xh * rate;
    }
  }
  SetRange(x, g.x_range, xh > 0 ? xh : DefaultHalf(x, sub, rate), "--x-range");
  SetRange(y, g.y_range, yh > 0 ? yh : DefaultHalf(y, sub, rate), "--y-range");
  return {x, y};
}

// A policy of epinet learn on the study's plant and model: its W, H where recorded, and the
// problem it belongs to (its own settings give n, the seed and b).
struct Policy {
  std::string path;
  Eigen::MatrixXd W;
  std::optional<Eigen::MatrixXd> H;
  std::unique_ptr<Subject> subject;
};

Policy LoadPolicy(const std::string& path, const Settings& study) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw ConfigError("--policy " + path + ": no such file");
  const fs::path dir = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : fs::path(".");
  const fs::path cfg = dir / "config.json";
  if (!fs::exists(cfg, ec))
    throw ConfigError("--policy " + path + ": no config.json beside it (the settings that give n and b)");
  const json res = ReadJsonFile(path);
  Policy p;
  p.path = path;
  p.W = MatrixField(res, "W", path);
  if (res.contains("H")) p.H = MatrixField(res, "H", path);
  Config c = ConfigFromFile(cfg.string(), Config{});
  if (c.values.plant != study.plant)
    throw ConfigError("--policy " + path + " is a " + c.values.plant + " policy, not " + study.plant);
  c.values.backend = BackendKind::kMujoco;
  c.values.lesion.reset();
  c.values.W0 = InitialPolicy::kZero;  // the policy is W
  ResolveOptions options;
  options.allow_unused_keys = true;
  const Settings s = Resolve(c, options);
  if (fs::weakly_canonical(s.model, ec) != fs::weakly_canonical(study.model, ec))
    throw ConfigError("--policy " + path + " was learned on " + s.model + ", not the study's model " + study.model);
  std::optional<Eigen::MatrixXd> b;
  const fs::path prob = dir / "problem.json";
  if (fs::exists(prob, ec)) b = MatrixField(ReadJsonFile(prob.string()), "b", prob.string());
  p.subject = MakeSubject(s, b ? &*b : nullptr);
  const Problem& pr = p.subject->pr;
  if (b && (b->rows() != pr.b.rows() || b->cols() != pr.b.cols()))
    throw ConfigError(prob.string() + ": b has the wrong shape");
  if (p.W.rows() != s.n || p.W.cols() != s.state_dim())
    throw ConfigError(path + ": W is " + std::to_string(p.W.rows()) + "x" + std::to_string(p.W.cols()) +
                      ", expected n x n' = " + std::to_string(s.n) + "x" + std::to_string(s.state_dim()));
  if (p.H && (p.H->rows() != s.state_dim() + s.n || p.H->cols() != p.H->rows()))
    throw ConfigError(path + ": H is not (n'+n) x (n'+n)");
  if (s.m() != study.m() || s.state_dim() - s.n != study.state_dim() - study.n)
    throw ConfigError("--policy " + path + " maps other joints than the study");
  return p;
}

struct Entry {  // a controller and the problem it runs on
  RoaController c;
  const Subject* subject = nullptr;
  std::optional<Eigen::MatrixXd> H;
};

// The model's control limits about the operating control, per mapped actuator (±inf: none).
std::pair<Eigen::VectorXd, Eigen::VectorXd> ActuatorLimits(const Subject& sub) {
  const mjModel* m = sub.backend->model().get();
  const JointMapping& map = sub.backend->mapping();
  const OperatingPoint& op = sub.backend->operating_point();
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(map.a(), -kInf), hi = Eigen::VectorXd::Constant(map.a(), kInf);
  for (int k = 0; k < map.a(); ++k) {
    const int id = map.actuators[k];
    if (!m->actuator_ctrllimited[id]) continue;
    const double c0 = sub.pr.plant().holds_operating_point() && op.ctrl.size() > id ? op.ctrl(id) : 0.0;
    lo(k) = m->actuator_ctrlrange[2 * id] - c0;
    hi(k) = m->actuator_ctrlrange[2 * id + 1] - c0;
  }
  return {lo, hi};
}

struct EpisodeOut {
  RoaPoint p;
  // Per Lyapunov candidate (RunPoint's Ps): the smallest V(Ω_t) of a state of the episode whose
  // successor Ω_{t+1} did not have a smaller V, fell or diverged (inf if none).
  std::vector<double> violation;
  long transitions = 0;  // one-period transitions observed (samples of the map)
};

EpisodeOut RunPoint(Plant& plant, const Subject& sub, const Eigen::MatrixXd& W, const Eigen::VectorXd& Omega0,
                    int steps, const std::vector<Lyapunov>& Ps) {
  const Settings& s = sub.s;
  const PlantSpec& spec = sub.pr.plant();
  const std::function<bool(const Eigen::VectorXd&)> fell = spec.Fell(s);
  EpisodeOut out;
  out.violation.assign(Ps.size(), kInf);
  std::vector<double> v_last(Ps.size()), v_before(Ps.size());  // V(Ω_t), V(Ω_{t−1})
  int last_out = -1;  // the last step not within the return rule
  ClosedLoopOptions o;
  o.steps = steps;
  o.divergence_bound = s.divergence_bound;
  o.stop = fell;
  o.observe = [&](int t, const Eigen::VectorXd& Omega) {
    if (!spec.Returned(s, Omega)) last_out = t;
    for (size_t k = 0; k < Ps.size(); ++k) {
      const double v = Omega.dot(*Ps[k].P * Omega);
      if (t > 0 && !(v < v_last[k]) && v_last[k] >= Ps[k].floor) out.violation[k] = std::min(out.violation[k], v_last[k]);
      v_before[k] = v_last[k];
      v_last[k] = v;
    }
    out.transitions += t > 0;
  };
  const LimitCounts l0 = plant.limit_counts();
  const ClosedLoopResult r = RunClosedLoop(plant, W, Omega0, o);
  for (size_t k = 0; k < Ps.size(); ++k) {
    if (r.diverged) out.violation[k] = std::min(out.violation[k], v_last[k]);  // its successor diverged
    if (r.stopped && r.steps > 0) out.violation[k] = std::min(out.violation[k], v_before[k]);  // its successor fell
  }
  const LimitCounts l1 = plant.limit_counts();
  out.p.limit_steps = (l1.ctrl_clamped - l0.ctrl_clamped) + (l1.joint_limit - l0.joint_limit);
  out.p.time_to_return = kNaN;
  if (r.diverged) {
    out.p.outcome = "diverged";
  } else if (r.stopped) {
    out.p.outcome = "fell";
  } else if (last_out < r.steps) {
    out.p.outcome = "returned";
    out.p.time_to_return = (last_out + 1) * s.dt;
  } else {
    out.p.outcome = out.p.limit_steps > 0 ? "limit" : "stayed";
  }
  return out;
}

// Grid value i of N on [lo, hi]: the ends and a centre at 0 of a symmetric range are exact.
double GridValue(const RoaAxis& a, int i, int N) { return (a.lo * (N - 1 - i) + a.hi * i) / (N - 1); }

// The generic slice's half range along x: twice the largest start x = δ (δ = 1 deg or 1 cm,
// doubled while it returns, at most the default range) from which W* of MuJoCo's linearisation
// returns on MuJoCo, so that the map shows the basin's edge; the default range when W* does not
// exist, one unit when even the first start is lost.
double ProbeHalfRange(const RoaAxis& x, const Subject& sub) {
  const double full = DefaultHalf(x, sub, 1.0);
  const AugmentedSystem ref = sub.pr.ReferenceSystem();
  Eigen::MatrixXd W;
  try {
    W = DiscountedDare(ref.A, ref.B, sub.pr.cost.Q, sub.pr.cost.R, sub.s.gamma).W;
  } catch (const std::exception&) {
    return full;
  }
  const std::unique_ptr<MujocoPlant> plant = sub.backend->MakeMujocoPlant(sub.pr);
  const double unit = x.unit == "deg" ? 1.0 : 0.01;
  double last = 0;
  for (double d = unit; d <= full; d *= 2) {
    Eigen::VectorXd O = Eigen::VectorXd::Zero(sub.s.state_dim());
    O(x.index) = d * x.scale;
    if (RunPoint(*plant, sub, W, O, sub.pr.plant().task_steps(sub.s)).p.outcome != "returned") break;
    last = d;
  }
  return last > 0 ? std::min(full, 2 * last) : unit;
}

// The slice's 1-D basin along x at y = 0 (the grid row nearest y = 0): the largest x ≥ 0 up to
// which every grid start returned (NaN if the start at x = 0 did not), as `epinet gap` reports it.
double BasinAlongX(const std::vector<RoaPoint>& pts, const RoaAxis& x, const RoaAxis& y, int N) {
  int row = 0;
  for (int iy = 0; iy < N; ++iy) {
    const double v = GridValue(y, iy, N), best = GridValue(y, row, N);
    if (std::abs(v) < std::abs(best)) row = iy;
  }
  double basin = kNaN;
  for (int ix = 0; ix < N; ++ix) {
    const RoaPoint& p = pts[static_cast<size_t>(row) * N + ix];
    if (p.x < -1e-12 * (x.hi - x.lo)) continue;
    if (p.outcome != "returned") break;
    basin = p.x;
  }
  return basin;
}

double Fraction(long a, long b) { return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : kNaN; }

}  // namespace

Eigen::MatrixXd ValueFromQFunction(const Eigen::MatrixXd& H, const Eigen::MatrixXd& W) {
  const Eigen::Index dim = W.cols(), n = W.rows();
  if (H.rows() != dim + n || H.cols() != dim + n)
    throw std::invalid_argument("ValueFromQFunction: H must be (n'+n) x (n'+n) for W n x n'");
  Eigen::MatrixXd IW(dim + n, dim);
  IW << Eigen::MatrixXd::Identity(dim, dim), W;
  const Eigen::MatrixXd P = IW.transpose() * H * IW;
  return 0.5 * (P + P.transpose());
}

std::pair<RoaAxis, RoaAxis> ResolveRoaAxes(const Config& base, const RoaSettings& g) {
  const std::unique_ptr<Subject> sub = MakeSubject(ResolveStudy(base));
  return AxesFor(*sub, g);
}

RoaResult RunRoa(const Config& base, const RoaSettings& g) {
  const Settings s = ResolveStudy(base);
  const std::unique_ptr<Subject> study = MakeSubject(s);
  const auto [X, Y] = AxesFor(*study, g);
  std::vector<Policy> policies;
  for (const std::string& path : g.policies) policies.push_back(LoadPolicy(path, s));

  // The controllers: W* of MuJoCo's linearisation, W* of the paper's model (paper plants), each
  // policy; every one on its own problem (b).
  std::vector<Entry> entries;
  const Problem& pr = study->pr;
  auto add_star = [&](const std::string& name, const std::string& source, const AugmentedSystem& sys) {
    Entry e;
    e.c.name = name;
    e.c.source = source;
    try {
      e.c.W = DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, s.gamma).W;
    } catch (const std::exception& ex) {
      throw ConfigError(std::string("W* (") + source + "): " + ex.what());
    }
    e.subject = study.get();
    entries.push_back(std::move(e));
  };
  if (g.stars) {
    add_star("W_star_mujoco", "W* of MuJoCo's discrete linearisation", pr.ReferenceSystem());
    if (pr.plant().paper_plant()) add_star("W_star_paper", "W* of the paper's Euler model", pr.PaperSystem());
  }
  for (size_t i = 0; i < policies.size(); ++i) {
    Entry e;
    const fs::path p(policies[i].path);
    std::string name = p.has_parent_path() ? p.parent_path().filename().string() : p.stem().string();
    if (name.empty() || name == ".") name = "policy";
    for (const Entry& other : entries)
      if (other.c.name == name) name += "_" + std::to_string(i + 1);
    e.c.name = name;
    e.c.source = "learned: " + policies[i].path;
    e.c.W = policies[i].W;
    e.H = policies[i].H;
    e.subject = policies[i].subject.get();
    entries.push_back(std::move(e));
  }
  for (const RoaPolicy& p : g.given) {
    if (p.W.rows() != s.n || p.W.cols() != s.state_dim())
      throw std::invalid_argument("RunRoa: policy " + p.name + " has the wrong shape");
    Entry e;
    e.c.name = p.name;
    e.c.source = "given";
    e.c.W = p.W;
    e.H = p.H;
    e.subject = study.get();
    entries.push_back(std::move(e));
  }
  if (entries.empty()) throw ConfigError("roa: no controller to study");

  const int N = g.points, steps = pr.plant().task_steps(s);
  const int threads = g.jobs > 0 ? g.jobs : std::max(1u, std::thread::hardware_concurrency());
  ThreadTeam team(threads);
  // Per team slot, per subject: a MuJoCo plant and the linearisation with the control limits.
  std::vector<const Subject*> subjects = {study.get()};
  for (const Policy& p : policies) subjects.push_back(p.subject.get());
  std::vector<std::vector<std::unique_ptr<MujocoPlant>>> mj(team.size());
  std::vector<std::vector<std::unique_ptr<LinearPlant>>> lin(team.size());
  for (int slot = 0; slot < team.size(); ++slot)
    for (const Subject* sub : subjects) {
      mj[slot].push_back(sub->backend->MakeMujocoPlant(sub->pr));
      auto l = std::make_unique<LinearPlant>(sub->pr.reference, sub->pr.b, sub->s.dt);
      const auto [lo, hi] = ActuatorLimits(*sub);
      l->SetActuatorLimits(lo, hi);
      lin[slot].push_back(std::move(l));
    }
  auto subject_index = [&](const Subject* sub) {
    return static_cast<size_t>(std::find(subjects.begin(), subjects.end(), sub) - subjects.begin());
  };
  auto start = [&](int ix, int iy, int dim) {
    Eigen::VectorXd O = Eigen::VectorXd::Zero(dim);
    O(X.index) += GridValue(X, ix, N) * X.scale;
    O(Y.index) += GridValue(Y, iy, N) * Y.scale;
    return O;
  };

  // The Lyapunov candidates of each controller: P from the known model (the closed loop's
  // Lyapunov equation on MuJoCo's linearisation) and P from the learned H.
  struct Candidate {
    RoaCertificate cert;
    Eigen::MatrixXd P;
    double vmax = 0;  // the largest V of a grid start
  };
  std::vector<std::vector<Candidate>> candidates(entries.size());
  for (size_t ci = 0; ci < entries.size(); ++ci) {
    const Entry& e = entries[ci];
    const AugmentedSystem ref = e.subject->pr.ReferenceSystem();
    const Eigen::MatrixXd Acl = ref.A + ref.B * e.c.W;
    auto add = [&](const char* source, const std::optional<Eigen::MatrixXd>& P0, const std::string& why_not) {
      Candidate c;
      c.cert.controller = e.c.name;
      c.cert.source = source;
      c.cert.why_not = why_not;
      if (P0) {
        const Eigen::MatrixXd P = 0.5 * (*P0 + P0->transpose());
        if (!P.allFinite() || Eigen::LLT<Eigen::MatrixXd>(P).info() != Eigen::Success) {
          c.cert.why_not = "P is not positive definite";
        } else {
          c.P = P;
          c.cert.available = true;
          for (size_t pi = 0; pi < static_cast<size_t>(N) * N; ++pi) {
            const Eigen::VectorXd O = start(static_cast<int>(pi % N), static_cast<int>(pi / N), P.rows());
            c.vmax = std::max(c.vmax, O.dot(P * O));
          }
          const Eigen::MatrixXd dP = Acl.transpose() * P * Acl - P;
          c.cert.decreases_on_linearisation =
              Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (dP + dP.transpose())).eigenvalues().maxCoeff() < 0;
        }
      }
      candidates[ci].push_back(std::move(c));
    };
    try {
      const Eigen::MatrixXd Qbar = e.subject->pr.cost.Q + e.c.W.transpose() * e.subject->pr.cost.R * e.c.W;
      add("lyapunov", DiscountedLyapunov(Acl, Qbar, 1.0), "");
    } catch (const std::exception&) {
      add("lyapunov", std::nullopt, "the closed loop is unstable on MuJoCo's linearisation (no Lyapunov matrix)");
    }
    if (e.H) add("learned_H", ValueFromQFunction(*e.H, e.c.W), "");
  }
  // The noise floor of the certificates: below 1e-9 of the slice's largest V (states within
  // about 3e-5 of its range) whether V decreases over one period is decided by rounding.
  constexpr double kNoiseFloor = 1e-9;
  auto usable = [&](size_t ci) {
    std::vector<Lyapunov> Ps;
    for (const Candidate& c : candidates[ci])
      if (c.cert.available) Ps.push_back({&c.P, kNoiseFloor * c.vmax});
    return Ps;
  };

  // The grid episodes: every (controller, plant, point) its own output, in parallel. Every
  // transition of a MuJoCo episode is also a sample of the one-period map for the certificates.
  const size_t per = static_cast<size_t>(N) * N;
  std::vector<std::vector<std::vector<double>>> along(entries.size(), std::vector<std::vector<double>>(per));
  std::vector<std::vector<long>> transitions(entries.size(), std::vector<long>(per, 0));
  for (Entry& e : entries) {
    e.c.mujoco.resize(per);
    e.c.linearised.resize(per);
  }
  const long long total = static_cast<long long>(entries.size() * per * 2);
  std::atomic<long long> done{0};
  std::mutex progress_mutex;
  ParallelFor(&team, static_cast<std::ptrdiff_t>(total), [&](std::ptrdiff_t k, int slot) {
    const size_t ci = static_cast<size_t>(k) / (2 * per), rem = static_cast<size_t>(k) % (2 * per);
    const bool on_mujoco = rem < per;
    const size_t pi = rem % per;
    const int ix = static_cast<int>(pi % N), iy = static_cast<int>(pi / N);
    Entry& e = entries[ci];
    const size_t si = subject_index(e.subject);
    Plant& plant = on_mujoco ? static_cast<Plant&>(*mj[slot][si]) : static_cast<Plant&>(*lin[slot][si]);
    const std::vector<Lyapunov> Ps = on_mujoco ? usable(ci) : std::vector<Lyapunov>{};
    EpisodeOut o = RunPoint(plant, *e.subject, e.c.W, start(ix, iy, e.subject->s.state_dim()), steps, Ps);
    o.p.ix = ix;
    o.p.iy = iy;
    o.p.x = GridValue(X, ix, N);
    o.p.y = GridValue(Y, iy, N);
    if (on_mujoco) {
      along[ci][pi] = std::move(o.violation);
      transitions[ci][pi] = o.transitions;
      e.c.mujoco[pi] = o.p;
    } else {
      e.c.linearised[pi] = o.p;
    }
    const long long d = ++done;
    if (g.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      g.progress(d, total);
    }
  });

  // Certificates: the smallest V of a violating sample bounds each candidate's level.
  RoaResult res;
  for (size_t ci = 0; ci < entries.size(); ++ci) {
    const Entry& e = entries[ci];
    const Subject& sub = *e.subject;
    const int dim = sub.s.state_dim();
    size_t used = 0;  // index among the usable candidates (the episodes' violation vectors)
    for (Candidate& cand : candidates[ci]) {
      RoaCertificate& cert = cand.cert;
      if (!cert.available) {
        res.certificates.push_back(cert);
        continue;
      }
      const size_t kk = used++;
      const Eigen::MatrixXd& P = cand.P;
      const std::string& which = cert.source;
      Eigen::LLT<Eigen::MatrixXd> llt(P);
      auto V = [&](const Eigen::VectorXd& O) { return O.dot(P * O); };
      const std::function<bool(const Eigen::VectorXd&)> fell = sub.pr.plant().Fell(sub.s);
      // A violation: V does not decrease over one period, the state or its successor fell or diverged.
      auto violates = [&](const Eigen::VectorXd& O, const Eigen::VectorXd& O1) {
        if (fell && fell(O)) return true;
        if (!O1.allFinite() || O1.norm() > sub.s.divergence_bound) return true;
        if (fell && fell(O1)) return true;
        return !(V(O1) < V(O));
      };
      std::vector<double> Vgrid(per);
      double vmax = 0, violation_level = kInf;
      for (size_t pi = 0; pi < per; ++pi) {
        const int ix = static_cast<int>(pi % N), iy = static_cast<int>(pi / N);
        const Eigen::VectorXd O = start(ix, iy, dim);
        Vgrid[pi] = V(O);
        vmax = std::max(vmax, Vgrid[pi]);
        if (fell && fell(O)) {
          ++cert.violations;
          violation_level = std::min(violation_level, Vgrid[pi]);
        }
        const double v = along[ci][pi][kk];
        if (std::isfinite(v)) {
          ++cert.violations;
          violation_level = std::min(violation_level, v);
        }
        cert.samples_trajectory += transitions[ci][pi];
      }
      cert.samples_slice = static_cast<long>(per);
      // Full-state samples: levels uniform in (0, vmax], directions uniform on the ellipsoid
      // (Ω = √v L⁻ᵀ z/‖z‖, z ~ N(0, I)); the draws come from the run's seed and the certificate.
      std::vector<Eigen::VectorXd> samples(static_cast<size_t>(g.samples));
      Rng rng(s.seed ^ Fnv1a64("roa " + e.c.name + " " + which));
      std::normal_distribution<double> normal(0.0, 1.0);
      std::uniform_real_distribution<double> uniform(0.0, 1.0);
      const Eigen::MatrixXd U = llt.matrixU();
      for (Eigen::VectorXd& O : samples) {
        Eigen::VectorXd z(dim);
        for (int i = 0; i < dim; ++i) z(i) = normal(rng);
        const double v = vmax * (1.0 - uniform(rng));  // (0, vmax]
        O = U.triangularView<Eigen::Upper>().solve(z / z.norm()) * std::sqrt(v);
      }
      std::vector<char> bad(samples.size(), 0);
      const size_t si = subject_index(&sub);
      ParallelFor(&team, static_cast<std::ptrdiff_t>(samples.size()), [&](std::ptrdiff_t k, int slot) {
        MujocoPlant& plant = *mj[slot][si];
        const Eigen::VectorXd& O = samples[static_cast<size_t>(k)];
        plant.Reset(O);
        const Eigen::VectorXd O1 = plant.Step(e.c.W * O);
        bad[static_cast<size_t>(k)] = violates(O, O1) ? 1 : 0;
      });
      for (size_t k = 0; k < samples.size(); ++k)
        if (bad[k] && V(samples[k]) >= kNoiseFloor * cand.vmax) {
          ++cert.violations;
          violation_level = std::min(violation_level, V(samples[k]));
        }
      cert.samples_full = static_cast<long>(samples.size());
      cert.available = true;
      cert.max_sampled_level = vmax;
      cert.at_sampled_bound = !std::isfinite(violation_level);
      cert.level = cert.at_sampled_bound ? vmax : violation_level;
      long returned = 0;
      for (size_t pi = 0; pi < per; ++pi) {
        const bool ret = e.c.mujoco[pi].outcome == "returned";
        returned += ret;
        if (Vgrid[pi] < cert.level) {
          ++cert.inside;
          cert.inside_not_returned += !ret;
        }
      }
      cert.slice_fraction = Fraction(cert.inside, static_cast<long>(per));
      cert.basin_fraction = Fraction(cert.inside - cert.inside_not_returned, returned);
      Eigen::Matrix2d Ps;
      Ps << P(X.index, X.index) * X.scale * X.scale, P(X.index, Y.index) * X.scale * Y.scale,
          P(Y.index, X.index) * Y.scale * X.scale, P(Y.index, Y.index) * Y.scale * Y.scale;
      cert.P_slice = Ps;
      cert.ellipse_area = M_PI * cert.level / std::sqrt(std::max(Ps.determinant(), 1e-300));
      res.certificates.push_back(cert);
    }
    res.controllers.push_back(e.c);
  }

  res.x = X;
  res.y = Y;
  res.points = N;
  res.dt = s.dt;
  res.steps = steps;
  const double cell = (X.hi - X.lo) * (Y.hi - Y.lo) / (static_cast<double>(N - 1) * (N - 1));
  json& sm = res.summary;
  sm["plant"] = pr.plant().name();
  sm["model"] = study->backend->model_path();
  sm["seed"] = s.seed;
  sm["dt"] = s.dt;
  sm["steps"] = steps;
  sm["return_rule"] = pr.plant().ReturnRule();
  sm["fall_angle_deg"] = s.fall_angle_deg;
  sm["axes"] = json::array();
  for (const RoaAxis* a : {&X, &Y})
    sm["axes"].push_back({{"name", a->name}, {"unit", a->unit}, {"lo", a->lo}, {"hi", a->hi}, {"index", a->index}});
  sm["points"] = N;
  sm["cell_area"] = cell;
  sm["linear_prediction"] = "the same closed loop on MuJoCo's discrete linearisation at the operating point, with "
                            "the model's control ranges (about the operating control) clamped";
  sm["noise_floor"] = kNoiseFloor;
  sm["certificate"] =
      "largest level c such that V(Ω') < V(Ω) over one control period on MuJoCo, and neither Ω nor Ω' fell or "
      "diverged, at every sampled state with V(Ω) < c (the slice's grid starts, every transition of their MuJoCo "
      "episodes, and full-state samples) with V(Ω) at least noise_floor times the slice's largest V: evidence, not "
      "a proof";
  json ctrls = json::object();
  for (const RoaController& c : res.controllers) {
    json per_plant = json::object();
    for (const auto& [pname, pts] : {std::pair<const char*, const std::vector<RoaPoint>*>{"mujoco", &c.mujoco},
                                     {"linearised", &c.linearised}}) {
      std::map<std::string, long> counts;
      for (const RoaPoint& p : *pts) ++counts[p.outcome];
      const double basin = BasinAlongX(*pts, X, Y, N);
      per_plant[pname] = {{"counts", counts},
                          {"returned_fraction", Fraction(counts["returned"], static_cast<long>(per))},
                          {"basin_area", counts["returned"] * cell},
                          {"basin_along_x_at_y0", std::isfinite(basin) ? json(basin) : json(nullptr)}};
    }
    ctrls[c.name] = {{"source", c.source}, {"plants", per_plant}};
  }
  for (const RoaCertificate& cert : res.certificates) {
    json j = {{"source", cert.source}, {"available", cert.available}};
    if (!cert.available) {
      j["why_not"] = cert.why_not;
    } else {
      j.update({{"level", cert.level},
                {"at_sampled_bound", cert.at_sampled_bound},
                {"max_sampled_level", cert.max_sampled_level},
                {"decreases_on_linearisation", cert.decreases_on_linearisation},
                {"samples_slice", cert.samples_slice},
                {"samples_trajectory", cert.samples_trajectory},
                {"samples_full", cert.samples_full},
                {"state_dim", entries.front().subject->s.state_dim()},
                {"violations", cert.violations},
                {"inside", cert.inside},
                {"inside_not_returned", cert.inside_not_returned},
                {"slice_fraction", cert.slice_fraction},
                {"basin_fraction", std::isfinite(cert.basin_fraction) ? json(cert.basin_fraction) : json(nullptr)},
                {"certified_area", cert.inside * cell},
                {"ellipse_area", cert.ellipse_area},
                {"P_slice", MatrixToJson(cert.P_slice)}});
    }
    ctrls[cert.controller]["certificates"][cert.source] = j;
  }
  sm["controllers"] = ctrls;
  return res;
}

}  // namespace epinet
