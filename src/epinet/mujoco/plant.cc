#include "epinet/mujoco/plant.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "epinet/models/linear_model.h"

namespace epinet {
namespace {

// MuJoCo's count of non-finite or huge values it met (and silently repaired by resetting).
int BadStateWarnings(const mjData* d) {
  return d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number +
         d->warning[mjWARN_BADQACC].number + d->warning[mjWARN_BADCTRL].number;
}

}  // namespace

MujocoPlant::MujocoPlant(MjModelPtr model, JointMapping mapping, Eigen::MatrixXd b, double dt,
                         Eigen::VectorXd origin)
    : model_(std::move(model)),
      mapping_(std::move(mapping)),
      b_(std::move(b)),
      dt_(dt),
      substeps_(SubstepCount(model_.get(), dt)),
      m_(mapping_.m()),
      n_(static_cast<int>(b_.cols())) {
  const mjModel* m = model_.get();
  if (b_.rows() != mapping_.a())
    throw std::invalid_argument("readout b has " + std::to_string(b_.rows()) + " rows, the mapping has " +
                                std::to_string(mapping_.a()) + " actuators");
  if (n_ < 1) throw std::invalid_argument("readout b has no columns (n = 0)");
  if (origin.size() == 0) {
    origin.resize(m_);
    for (int i = 0; i < m_; ++i) origin(i) = m->qpos0[mapping_.qpos_adr[i]];
  }
  if (origin.size() != m_)
    throw std::invalid_argument("origin has size " + std::to_string(origin.size()) + ", expected " +
                                std::to_string(m_));
  origin_ = std::move(origin);
  data_ = MakeMujocoData(m);
  b_eff_ = b_;
  x_ = Eigen::VectorXd::Zero(n_);
  ctrl_ = Eigen::VectorXd::Zero(mapping_.a());
  Omega_ = Eigen::VectorXd::Zero(state_dim());
  clamped_per_actuator_.assign(mapping_.a(), 0);
  limit_per_joint_.assign(m->njnt, 0);
  limit_per_tendon_.assign(m->ntendon, 0);
  joint_hit_.assign(m->njnt, 0);
  tendon_hit_.assign(m->ntendon, 0);
  Reset(Omega_);
}

void MujocoPlant::SetOperatingPoint(const Eigen::VectorXd& qpos, const Eigen::VectorXd& ctrl0) {
  const mjModel* m = model_.get();
  if (qpos.size() != m->nq || ctrl0.size() != m->nu)
    throw std::invalid_argument("operating point has " + std::to_string(qpos.size()) + " qpos and " +
                                std::to_string(ctrl0.size()) + " ctrl entries, the model " + std::to_string(m->nq) +
                                " and " + std::to_string(m->nu));
  op_qpos_ = qpos;
  op_ctrl_ = ctrl0;
}

void MujocoPlant::Reset(const Eigen::VectorXd& Omega0) {
  if (Omega0.size() != state_dim())
    throw std::invalid_argument("Reset: state has size " + std::to_string(Omega0.size()) + ", expected " +
                                std::to_string(state_dim()));
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  if (op_qpos_.size()) {
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = op_qpos_(i);
    for (int i = 0; i < m->nu; ++i) d->ctrl[i] = op_ctrl_(i);
  }
  for (int i = 0; i < m_; ++i) {
    d->qpos[mapping_.qpos_adr[i]] = origin_(i) + Omega0(i);
    d->qvel[mapping_.dof_adr[i]] = Omega0(m_ + i);
  }
  x_ = Omega0.tail(n_);
  mj_forward(m, d);  // derived quantities consistent with qpos for observers and renderers
  ReadState();
}

void MujocoPlant::ReadState() {
  const mjData* d = data_.get();
  for (int i = 0; i < m_; ++i) {
    Omega_(i) = d->qpos[mapping_.qpos_adr[i]] - origin_(i);
    Omega_(m_ + i) = d->qvel[mapping_.dof_adr[i]];
  }
  Omega_.tail(n_) = x_;
}

const Eigen::VectorXd& MujocoPlant::Step(const Eigen::VectorXd& u) {
  if (u.size() != n_)
    throw std::invalid_argument("Step: input has size " + std::to_string(u.size()) + ", expected " +
                                std::to_string(n_));
  ctrl_.noalias() = b_eff_ * x_;  // F = b x_t, held over the period
  x_next_.noalias() = x_ + dt_ * u;
  Simulate(true);
  return Omega_;
}

const Eigen::VectorXd& MujocoPlant::StepActuators(const Eigen::VectorXd& F) {
  if (F.size() != mapping_.a())
    throw std::invalid_argument("StepActuators: input has size " + std::to_string(F.size()) + ", expected " +
                                std::to_string(mapping_.a()));
  ctrl_ = F;
  x_next_ = x_;
  Simulate(false);
  return Omega_;
}

void MujocoPlant::Simulate(bool add_operating) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  bool clamped = false;
  for (int j = 0; j < mapping_.a(); ++j) {
    const int id = mapping_.actuators[j];
    double c = ctrl_(j);
    if (add_operating && op_ctrl_.size()) c += op_ctrl_(id);  // ctrl = ctrl* + b x (generic plant)
    if (m->actuator_ctrllimited[id]) {
      const double raw = c;
      c = std::clamp(c, m->actuator_ctrlrange[2 * id], m->actuator_ctrlrange[2 * id + 1]);
      if (c != raw) {
        clamped = true;
        ++clamped_per_actuator_[j];
      }
    }
    d->ctrl[id] = c;
  }
  const int bad_before = BadStateWarnings(d);
  bool limited = false;
  // Joint and tendon limits active in any substep of the period (their constraint rows).
  auto scan_limits = [&] {
    for (int i = 0; i < d->nefc; ++i) {
      if (d->efc_type[i] == mjCNSTR_LIMIT_JOINT) {
        joint_hit_[d->efc_id[i]] = 1;
        limited = true;
      } else if (d->efc_type[i] == mjCNSTR_LIMIT_TENDON) {
        tendon_hit_[d->efc_id[i]] = 1;
        limited = true;
      }
    }
  };
  if (observer_) {
    for (int k = 0; k < substeps_; ++k) {
      mj_step(m, d);
      scan_limits();
      observer_(m, d, x_);
    }
  } else {
    for (int k = 0; k < substeps_; ++k) {
      mj_step(m, d);
      scan_limits();
    }
  }
  if (clamped) ++counts_.ctrl_clamped;
  if (limited) {
    ++counts_.joint_limit;
    for (int j = 0; j < m->njnt; ++j)
      if (joint_hit_[j]) {
        ++limit_per_joint_[j];
        joint_hit_[j] = 0;
      }
    for (int t = 0; t < m->ntendon; ++t)
      if (tendon_hit_[t]) {
        ++limit_per_tendon_[t];
        tendon_hit_[t] = 0;
      }
  }
  x_.swap(x_next_);
  ReadState();
  if (BadStateWarnings(d) != bad_before) Omega_.head(2 * m_).setConstant(std::numeric_limits<double>::quiet_NaN());
}

std::vector<double> MujocoPlant::SaveState() const {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  std::vector<double> out{d->time};
  auto put = [&](const mjtNum* p, int count) { out.insert(out.end(), p, p + count); };
  put(d->qpos, m->nq);
  put(d->qvel, m->nv);
  put(d->act, m->na);
  put(d->qacc_warmstart, m->nv);
  put(d->ctrl, m->nu);
  put(Omega_.data(), state_dim());
  return out;
}

void MujocoPlant::RestoreState(const std::vector<double>& state) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  const size_t expected = 1 + static_cast<size_t>(m->nq) + 2 * m->nv + m->na + m->nu + state_dim();
  if (state.size() != expected)
    throw std::invalid_argument("RestoreState: state has " + std::to_string(state.size()) + " values, expected " +
                                std::to_string(expected));
  const double* p = state.data();
  d->time = *p++;
  auto get = [&](mjtNum* dst, int count) {
    std::copy(p, p + count, dst);
    p += count;
  };
  get(d->qpos, m->nq);
  get(d->qvel, m->nv);
  get(d->act, m->na);
  get(d->qacc_warmstart, m->nv);
  get(d->ctrl, m->nu);
  Omega_ = Eigen::Map<const Eigen::VectorXd>(p, state_dim());
  x_ = Omega_.tail(n_);
  mj_forward(m, d);  // derived quantities from the restored state
}

Plant::NamedCounts MujocoPlant::clamped_actuators() const {
  NamedCounts out;
  for (int j = 0; j < mapping_.a(); ++j)
    if (clamped_per_actuator_[j] > 0) out.emplace_back(mapping_.actuator_names[j], clamped_per_actuator_[j]);
  return out;
}

Plant::NamedCounts MujocoPlant::limited_joints() const {
  const mjModel* m = model_.get();
  NamedCounts out;
  for (int j = 0; j < m->njnt; ++j)
    if (limit_per_joint_[j] > 0) out.emplace_back(MujocoName(m, mjOBJ_JOINT, j), limit_per_joint_[j]);
  for (int t = 0; t < m->ntendon; ++t)
    if (limit_per_tendon_[t] > 0) out.emplace_back("tendon " + MujocoName(m, mjOBJ_TENDON, t), limit_per_tendon_[t]);
  return out;
}

void MujocoPlant::SetLesion(const std::vector<int>& units) {
  b_eff_ = LesionReadout(b_, units);
  lesion_ = units;
}

EpisodeRecorder::EpisodeRecorder(double fps, RecordedEpisode header) : episode_(std::move(header)) {
  if (!(fps > 0) || !std::isfinite(fps)) throw std::invalid_argument("fps must be positive");
  period_ = 1.0 / fps;
}

void EpisodeRecorder::Add(const mjModel* m, const mjData* d, const Eigen::VectorXd& x) {
  RecordedFrame f;
  f.time = d->time;
  f.qpos = Eigen::Map<const Eigen::VectorXd>(d->qpos, m->nq);
  f.x = x;
  episode_.frames.push_back(std::move(f));
}

void EpisodeRecorder::Start(const MujocoPlant& plant) {
  episode_.frames.clear();
  episode_.lesion = plant.lesion();
  next_ = 0;
  Add(plant.model(), plant.data(), plant.x());
  next_ = 1;
}

MujocoPlant::SubstepObserver EpisodeRecorder::Observer() {
  return [this](const mjModel* m, const mjData* d, const Eigen::VectorXd& x) {
    // Half a timestep of slack: substep times are sums of floating-point timesteps.
    if (d->time + 0.5 * m->opt.timestep >= static_cast<double>(next_) * period_) {
      Add(m, d, x);
      while (static_cast<double>(next_) * period_ <= d->time + 0.5 * m->opt.timestep) ++next_;
    }
  };
}

RecordedEpisode RecordClosedLoop(MujocoPlant& plant, const Eigen::MatrixXd& W, const Eigen::VectorXd& Omega0,
                                 ClosedLoopOptions options, double fps, RecordedEpisode header,
                                 ClosedLoopResult* result) {
  if (!(fps > 0) || fps > 1.0 / plant.model()->opt.timestep + 1e-9)
    throw std::invalid_argument("fps must lie in (0, 1/timestep]");
  EpisodeRecorder rec(fps, std::move(header));
  MujocoPlant::SubstepObserver previous = plant.substep_observer();
  const auto observe = std::move(options.observe);
  options.observe = [&](int t, const Eigen::VectorXd& Omega) {
    if (t == 0) {  // after the Reset, before the first step
      rec.Start(plant);
      plant.SetSubstepObserver(rec.Observer());
    }
    if (observe) observe(t, Omega);
  };
  ClosedLoopResult r = RunClosedLoop(plant, W, Omega0, options);
  plant.SetSubstepObserver(std::move(previous));
  if (result) *result = std::move(r);
  return rec.Take();
}

}  // namespace epinet
