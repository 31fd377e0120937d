#include "epinet/learning/least_squares.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <thread>

#include "epinet/core/thread_team.h"
#include "epinet/learning/gram_kernels.h"

namespace epinet {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using gram::CholeskyLower;
using gram::CholeskySolveInPlace;
using gram::GramLower;
using gram::MultiplyTransposed;

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxCorrections = 5;

// The registry of solvers: the one place that knows every name (least_squares.h). A constant
// array, so that it is usable during static initialisation.
constexpr LstsqSolverInfo kSolvers[] = {
    {LstsqSolver::kAuto, "auto",
     "mixed or csne where the Cholesky factor and the corrections certify the result, else qr (the default)"},
    {LstsqSolver::kQR, "qr", "Householder QR, backward stable"},
    {LstsqSolver::kColPivQR, "colpiv_qr", "Householder QR with column pivoting (rank revealing)"},
    {LstsqSolver::kCSNE, "csne", "corrected semi-normal equations on the Cholesky factor of the Gram matrix"},
    {LstsqSolver::kCholQR2, "cholqr2", "CholeskyQR2: a second Gram matrix and Cholesky factor of Q1 = A R1^-1"},
    {LstsqSolver::kNormal, "normal", "normal equations by LDL^T (error ~ u kappa^2: for comparison only)"},
    {LstsqSolver::kMixed, "mixed", "semi-normal corrections on a single-precision Gram matrix, else csne"},
};

thread_local int t_default_threads = 0;  // ScopedLstsqThreads

}  // namespace

const std::vector<LstsqSolverInfo>& LstsqSolverTable() {
  static const std::vector<LstsqSolverInfo> table(std::begin(kSolvers), std::end(kSolvers));
  return table;
}

const char* ToString(LstsqSolver s) {
  for (const LstsqSolverInfo& e : kSolvers)
    if (e.solver == s) return e.name;
  return "unknown";
}

LstsqSolver ParseLstsqSolver(const std::string& name) {
  for (const LstsqSolverInfo& e : kSolvers)
    if (name == e.name) return e.solver;
  throw std::invalid_argument("unknown solver \"" + name + "\" (expected one of " + LstsqSolverNames() + ")");
}

std::string LstsqSolverNames(const std::string& separator) {
  std::string names;
  for (const LstsqSolverInfo& e : kSolvers) names += (names.empty() ? "" : separator) + e.name;
  return names;
}

ScopedLstsqThreads::ScopedLstsqThreads(int threads) : previous_(t_default_threads) {
  if (threads < 0) throw std::invalid_argument("ScopedLstsqThreads: threads must be >= 0");
  t_default_threads = threads;
}
ScopedLstsqThreads::~ScopedLstsqThreads() { t_default_threads = previous_; }

namespace {
// Threads of the team: the option, else this thread's default (ScopedLstsqThreads), else
// $OMP_NUM_THREADS, else the number of cores. Builds in which Eigen (OpenMP) or a BLAS
// parallelises the products themselves use one.
int TeamSize(int requested) {
#if (defined(_OPENMP) && !defined(EIGEN_DONT_PARALLELIZE)) || defined(EIGEN_USE_BLAS)
  (void)requested;
  return 1;
#else
  if (requested > 0) return requested;
  if (t_default_threads > 0) return t_default_threads;
  if (const char* env = std::getenv("OMP_NUM_THREADS")) {
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (end != env && v > 0) return static_cast<int>(std::min<long>(v, 256));
  }
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
#endif
}
}  // namespace

LeastSquares::LeastSquares(LstsqOptions options) : options_(options), mixed_outlook_(kInf) {
  if (!(options_.auto_cond_limit > 0.0))
    throw std::invalid_argument("LstsqOptions::auto_cond_limit must be positive");
  if (options_.threads < 0) throw std::invalid_argument("LstsqOptions::threads must be ≥ 0");
  threads_ = TeamSize(options_.threads);
}

LeastSquares::~LeastSquares() = default;
LeastSquares::LeastSquares(LeastSquares&&) noexcept = default;
LeastSquares& LeastSquares::operator=(LeastSquares&&) noexcept = default;

// Sizes every team slot's packing buffers for the Gram-matrix kernels of a T × p problem (the
// float Gram matrix too if in_float, CholeskyQR2's Q₁ if cholqr2), unless they already are. A
// solve calls it as well, so that a workspace without Reserve is complete after its first solve
// whichever thread ran which task.
void LeastSquares::ReservePacking(Index T, Index p, bool in_float, bool cholqr2) {
  Team();
  const bool same = T == packed_.T && p == packed_.p;
  if (same && (!in_float || packed_.in_float) && (!cholqr2 || packed_.cholqr2)) return;
  gram::ReserveGramPacking(T, p, in_float, cholqr2, p >= gram::kParallelCholesky, pack_);
  packed_ = {T, p, in_float || (same && packed_.in_float), cholqr2 || (same && packed_.cholqr2)};
}

ThreadTeam* LeastSquares::Team() {
  if (pack_.size() < static_cast<std::size_t>(threads_)) pack_.resize(threads_);
  if (threads_ < 2) return nullptr;
  if (!team_) team_ = std::make_unique<ThreadTeam>(threads_);
  return team_.get();
}

void LeastSquares::Reserve(Index T, Index p, LstsqSolver solver) {
  if (T < 0 || p < 0) throw std::invalid_argument("LeastSquares::Reserve: negative size");
  // qr and colpiv_qr need no Gram matrix (and never fall back to one).
  const bool gram = solver != LstsqSolver::kQR && solver != LstsqSolver::kColPivQR;
  if (gram) {
    Team();
    gram_.setZero(p, p);
  }
  scale_.setZero(p);
  diag_r_.setZero(p);
  hcoeffs_.setZero(std::min(T, p));
  qr_temp_.setZero(p);
  rhs_.setZero(T);
  vec_p_.setZero(p);
  vec_p2_.setZero(p);
  out_.theta.setZero(p);
  if (solver == LstsqSolver::kCholQR2) gram2_.setZero(p, p);
  // LDLT's own p × p copy. (Held by pointer: its sized constructor leaves the status unset, so
  // the object must not be copied or moved before compute().)
  if (solver == LstsqSolver::kNormal && (!ldlt_ || ldlt_->rows() != p))
    ldlt_ = std::make_unique<Eigen::LDLT<MatrixXd>>(p);
  if (solver == LstsqSolver::kAuto || solver == LstsqSolver::kMixed) {
    af_.setZero(T, p);
    gram_f_.setZero(p, p);
    vec_f_.setZero(p);
    partial_.setZero(p, gram::FusedChunkCount(T));
  }
  tiles_.clear();
  gram::AppendLowerTiles(0, p, tiles_);  // the longest task list of a solve
  tiles_.clear();
  if (gram && T >= p)
    ReservePacking(T, p, solver == LstsqSolver::kAuto || solver == LstsqSolver::kMixed,
                   solver == LstsqSolver::kCholQR2);
  mixed_outlook_ = kInf;  // a new problem: no prediction
}

const LstsqResult& LeastSquares::Solve(MatrixXd& Phi, const VectorXd& y, LstsqSolver solver) {
  const Index T = Phi.rows(), p = Phi.cols();
  if (y.size() != T)
    throw std::invalid_argument("least squares: y has " + std::to_string(y.size()) +
                                " entries, Φ has " + std::to_string(T) + " rows");
  diag_ = LstsqDiagnostics{};
  out_.rank = 0;
  out_.cond_estimate = 0.0;
  out_.full_rank = false;
  out_.used = solver;
  out_.theta.resize(p);
  scale_.resize(p);
  diag_r_.resize(p);

  switch (solver) {
    case LstsqSolver::kQR:
      Equilibrate(Phi);
      SolveQR(Phi, y);
      break;
    case LstsqSolver::kColPivQR:
      Equilibrate(Phi);
      SolveColPivQR(Phi, y);
      break;
    case LstsqSolver::kNormal:
      Equilibrate(Phi);
      SolveNormal(Phi, y);
      break;
    case LstsqSolver::kCSNE:
    case LstsqSolver::kCholQR2:
    case LstsqSolver::kMixed:
    case LstsqSolver::kAuto:
      // The Gram matrix of a wide (or empty) Φ is singular: QR determines the rank.
      if (T < p || p == 0) {
        diag_.fallback = "T < p: the Gram matrix is singular";
      } else if ((solver == LstsqSolver::kMixed ||
                  (solver == LstsqSolver::kAuto && p >= options_.mixed_min_unknowns &&
                   mixed_outlook_ <= kMixedOutlookLimit)) &&
                 SolveMixed(Phi, y)) {
        out_.used = LstsqSolver::kMixed;
        mixed_outlook_ = diag_.first_correction >= 0.0 ? diag_.first_correction : 0.0;
        break;
      } else if (SolveGram(Phi, y, /*cholqr2=*/solver == LstsqSolver::kCholQR2,
                           /*automatic=*/solver == LstsqSolver::kAuto)) {
        out_.used = solver == LstsqSolver::kCholQR2 ? LstsqSolver::kCholQR2 : LstsqSolver::kCSNE;
        mixed_outlook_ = out_.used == LstsqSolver::kCSNE && diag_.first_correction >= 0.0
                             ? kMixedOverDoubleRounding * diag_.first_correction
                             : kInf;
        break;
      }
      mixed_outlook_ = kInf;
      out_.used = LstsqSolver::kQR;
      Equilibrate(Phi);
      SolveQR(Phi, y);
      break;
  }
  if (!out_.full_rank) out_.theta.setConstant(kNaN);
  return out_;
}

// D = diag(‖φ_j‖), Φ := Φ D⁻¹ (the learner's original equilibration, bit for bit).
void LeastSquares::Equilibrate(MatrixXd& Phi) {
  const Index p = Phi.cols();
  scale_ = Phi.colwise().norm().transpose();
  for (Index j = 0; j < p; ++j) {
    if (!(scale_(j) > 0.0) || !std::isfinite(scale_(j))) scale_(j) = 1.0;
    Phi.col(j) /= scale_(j);
  }
}

// Corrections that do not converge, or a Q₁ far from orthonormal, show that κ lies beyond the Gram
// matrix's resolution although every pivot of its factor looked resolved: the rank is below p
// (the diagonal cannot say by how much).
void LeastSquares::ReportUnresolved() {
  out_.full_rank = false;
  out_.rank = std::min(out_.rank, static_cast<int>(diag_r_.size()) - 1);
}

void LeastSquares::FinishFromDiagonal(Index T, Index p) {
  const double dmax = diag_r_.size() ? diag_r_.maxCoeff() : 0.0;
  const double thresh = dmax * static_cast<double>(std::max(T, p)) * kEps;
  out_.rank = static_cast<int>((diag_r_.array() > thresh).count());
  out_.cond_estimate = (diag_r_.size() && diag_r_.minCoeff() > 0.0) ? dmax / diag_r_.minCoeff() : kInf;
  out_.full_rank = (T >= p) && out_.rank == p;
}

// Householder QR in place; the same Eigen kernels and operation order as
// Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>>(Φ).solve(y), without its allocations.
void LeastSquares::SolveQR(MatrixXd& Phi, const VectorXd& y) {
  using QRMatrix = Eigen::Ref<MatrixXd>;
  const Index T = Phi.rows(), p = Phi.cols(), size = std::min(T, p);
  hcoeffs_.resize(size);
  qr_temp_.resize(p);
  QRMatrix qr(Phi);
  Eigen::internal::householder_qr_inplace_blocked<QRMatrix, VectorXd>::run(qr, hcoeffs_, 48,
                                                                          qr_temp_.data());
  diag_r_ = qr.diagonal().cwiseAbs();
  FinishFromDiagonal(T, p);
  if (!out_.full_rank) return;
  rhs_ = y;
  rhs_.applyOnTheLeft(Eigen::HouseholderSequence<QRMatrix, VectorXd>(qr, hcoeffs_).setLength(size).adjoint());
  qr.topLeftCorner(size, size).triangularView<Eigen::Upper>().solveInPlace(rhs_.topRows(size));
  out_.theta = rhs_.topRows(size);
  out_.theta.array() /= scale_.array();
}

// Column-pivoting QR in place: Eigen::ColPivHouseholderQR<Eigen::Ref<Eigen::MatrixXd>>, as in
// the learner's original solver (a ColPivHouseholderQR<MatrixXd> would factorise a copy, and
// with EIGEN_USE_LAPACKE through a different LAPACK routine). It allocates O(p) vectors per
// solve; the solve below is the arithmetic of its solve() without the O(T) temporary.
void LeastSquares::SolveColPivQR(MatrixXd& Phi, const VectorXd& y) {
  const Index T = Phi.rows(), p = Phi.cols();
  Eigen::ColPivHouseholderQR<Eigen::Ref<MatrixXd>> colpiv(Phi);
  diag_r_ = colpiv.matrixQR().diagonal().cwiseAbs();
  FinishFromDiagonal(T, p);
  if (!out_.full_rank) return;
  const Index nz = colpiv.nonzeroPivots();
  if (nz == 0) {
    out_.theta.setZero();
  } else {
    rhs_ = y;
    rhs_.applyOnTheLeft(colpiv.householderQ().setLength(nz).adjoint());
    colpiv.matrixQR().topLeftCorner(nz, nz).triangularView<Eigen::Upper>().solveInPlace(rhs_.topRows(nz));
    const auto& perm = colpiv.colsPermutation().indices();
    for (Index i = 0; i < nz; ++i) out_.theta.row(perm.coeff(i)) = rhs_.row(i);
    for (Index i = nz; i < p; ++i) out_.theta.row(perm.coeff(i)).setZero();
  }
  out_.theta.array() /= scale_.array();
}

// Normal equations by LDLᵀ of G = AᵀA (comparison only: the error grows like κ²).
void LeastSquares::SolveNormal(MatrixXd& Phi, const VectorXd& y) {
  const Index T = Phi.rows(), p = Phi.cols();
  gram_.resize(p, p);
  gram_.setZero();
  gram_.selfadjointView<Eigen::Lower>().rankUpdate(Phi.transpose());
  if (!ldlt_) ldlt_ = std::make_unique<Eigen::LDLT<MatrixXd>>(p);
  ldlt_->compute(gram_.selfadjointView<Eigen::Lower>());
  diag_r_ = ldlt_->vectorD().cwiseAbs().cwiseSqrt();
  FinishFromDiagonal(T, p);
  if (!out_.full_rank) return;
  vec_p_.resize(p);
  vec_p_.noalias() = Phi.transpose() * y;
  out_.theta = ldlt_->solve(vec_p_);
  out_.theta.array() /= scale_.array();
}

bool LeastSquares::FactorGram(Index T, Index p, bool automatic) {
  ThreadTeam* const team = Team();
  const Index info = CholeskyLower(gram_, tiles_, team, pack_.data());
  const Index good = info < 0 ? p : info;  // pivots computed before any breakdown
  diag_r_.head(good) = gram_.diagonal().head(good);
  diag_r_.tail(p - good).setZero();
  const bool finite = diag_r_.allFinite();
  const double rmax = good > 0 && finite ? diag_r_.head(good).maxCoeff() : 0.0;
  const double thresh = rmax * std::sqrt(static_cast<double>(std::max(T, p)) * kEps);
  out_.rank = finite ? static_cast<int>((diag_r_.array() > thresh).count()) : 0;
  const double rmin = diag_r_.minCoeff();
  out_.cond_estimate = (finite && rmin > 0.0) ? rmax / rmin : kInf;
  out_.full_rank = (T >= p) && finite && info < 0 && out_.rank == p;
  if (!automatic) return out_.full_rank;
  if (!finite || info >= 0) {
    diag_.fallback = "the Cholesky factorisation of the Gram matrix broke down";
    return false;
  }
  if (!out_.full_rank) {
    diag_.fallback = "the Gram matrix does not resolve every pivot";
    return false;
  }
  if (!(out_.cond_estimate <= options_.auto_cond_limit)) {
    diag_.fallback = "cond_estimate above auto_cond_limit";
    return false;
  }
  return true;
}

// G = ΦᵀΦ, D² = diag(G), G_s = D⁻¹GD⁻¹ = RᵀR, then the semi-normal equations or CholeskyQR2.
bool LeastSquares::SolveGram(MatrixXd& Phi, const VectorXd& y, bool cholqr2, bool automatic) {
  using Clock = std::chrono::steady_clock;
  const Index T = Phi.rows(), p = Phi.cols();
  ReservePacking(T, p, /*in_float=*/false, cholqr2);
  ThreadTeam* const team = Team();
  const auto t0 = Clock::now();
  gram_.resize(p, p);
  GramLower(Phi, gram_, tiles_, team, pack_.data());
  // scale_ temporarily holds 1/D; the equilibration rule is the one of Equilibrate().
  for (Index j = 0; j < p; ++j) {
    const double s = std::sqrt(gram_(j, j));
    scale_(j) = (s > 0.0 && std::isfinite(s)) ? 1.0 / s : 1.0;
  }
  for (Index j = 0; j < p; ++j)
    gram_.col(j).tail(p - j).array() *= scale_.tail(p - j).array() * scale_(j);
  const auto t1 = Clock::now();
  diag_.gram_s = std::chrono::duration<double>(t1 - t0).count();
  const bool factored = FactorGram(T, p, automatic);
  const auto t2 = Clock::now();
  diag_.factor_s = std::chrono::duration<double>(t2 - t1).count();
  if (!factored) return !automatic;
  bool ok = true;
  if (cholqr2)
    SolveCholQR2(Phi, y);
  else
    ok = SolveSemiNormal(Phi, y, automatic);
  diag_.solve_s = std::chrono::duration<double>(Clock::now() - t2).count();
  return ok;
}

bool LeastSquares::SolveSemiNormal(const MatrixXd& Phi, const VectorXd& y, bool automatic) {
  const Index p = Phi.cols();
  ThreadTeam* const team = Team();
  const VectorXd& inv_d = scale_;
  VectorXd& x = out_.theta;  // scaled solution until the end
  vec_p_.resize(p);
  vec_p2_.resize(p);
  rhs_.resize(Phi.rows());
  // x₀ = (RᵀR)⁻¹ D⁻¹ Φᵀ y.
  MultiplyTransposed(Phi, y, x, team);
  x.array() *= inv_d.array();
  CholeskySolveInPlace(gram_, x);
  // Corrections until the predicted size of the next one, ρ̂ ε_k with ρ̂ = ε_k / ε_{k−1} the
  // measured contraction, is below kConvergedCorrection (at least two corrections unless the
  // first is already that small), or until they stop contracting.
  double previous = kInf;
  bool converged = false;
  for (int k = 0; k < kMaxCorrections; ++k) {
    // r = y − Φ D⁻¹ x,  δ = (RᵀR)⁻¹ D⁻¹ Φᵀ r,  x += δ.
    vec_p_ = x.cwiseProduct(inv_d);
    gram::Residual(Phi, vec_p_, y, rhs_, team);
    MultiplyTransposed(Phi, rhs_, vec_p2_, team);
    vec_p2_.array() *= inv_d.array();
    CholeskySolveInPlace(gram_, vec_p2_);
    x += vec_p2_;
    const double xn = x.norm(), dn = vec_p2_.norm();
    const double eps_k = xn > 0.0 ? dn / xn : (dn > 0.0 ? kInf : 0.0);
    diag_.correction = eps_k;
    diag_.corrections = k + 1;
    if (k == 0) diag_.first_correction = eps_k;
    if (!std::isfinite(eps_k)) break;
    const double contraction = k == 0 ? 1.0 : std::min(1.0, eps_k / previous);
    if (contraction * eps_k <= kConvergedCorrection) {
      converged = true;
      break;
    }
    if (k > 0 && contraction > kMaxContraction) break;  // stagnating or diverging
    previous = eps_k;
  }
  if (!converged) {
    if (automatic) {
      diag_.fallback = "the semi-normal corrections did not converge";
      return false;
    }
    ReportUnresolved();
    return true;
  }
  if (!x.allFinite()) {
    out_.full_rank = false;
    return true;
  }
  x.array() *= inv_d.array();  // θ = D⁻¹ x
  return true;
}

// The mixed-precision semi-normal equations (docs/method.md §2): A_f = fl₃₂(Φ D⁻¹), the float
// Gram matrix A_fᵀA_f = R_fᵀR_f (float Cholesky), and refinement in double with R_f as the
// preconditioner: x₀ = M⁻¹ D⁻¹Φᵀy, x_k = x_{k−1} + M⁻¹ D⁻¹Φᵀ(y − ΦD⁻¹x_{k−1}), M = R_fᵀR_f. The
// residual and its projection are formed in double from the untouched Φ (one fused pass), so
// the fixed point is the one of the corrected semi-normal equations; M only sets the contraction
// ρ ≈ ‖I − M⁻¹AᵀA‖ (≈ c u₃₂ κ², measured 1e-3…1e-1 on the learner's regressions). The stopping
// rule is SolveSemiNormal's; false (with mixed_fallback) where the float factor breaks down or
// the corrections do not converge within kMaxMixedCorrections.
bool LeastSquares::SolveMixed(const MatrixXd& Phi, const VectorXd& y) {
  using Clock = std::chrono::steady_clock;
  const Index T = Phi.rows(), p = Phi.cols();
  ReservePacking(T, p, /*in_float=*/true, /*cholqr2=*/false);
  ThreadTeam* const team = Team();
  const auto t0 = Clock::now();
  af_.resize(T, p);
  gram_f_.resize(p, p);
  vec_f_.resize(p);
  vec_p_.resize(p);
  vec_p2_.resize(p);
  rhs_.resize(T);
  partial_.resize(p, gram::FusedChunkCount(T));
  const VectorXd& inv_d = scale_;
  gram::EquilibrateToFloat(Phi, y, scale_, af_, vec_p_, team);
  if (!vec_p_.allFinite()) {
    diag_.mixed_fallback = "non-finite data";
    return false;
  }
  GramLower(af_, gram_f_, tiles_, team, pack_.data());
  const auto t1 = Clock::now();
  diag_.gram_s = std::chrono::duration<double>(t1 - t0).count();
  // The Cholesky factorisation in double of the float Gram matrix: a float factorisation would
  // add its own rounding (≈ p u₃₂ ‖G‖), which measured 5× the contraction on the learner's
  // regressions (0.1 against 0.02 at n = 20), for a saving of p³/6 flops. The factor is rounded
  // back to float for the triangular solves of the refinement.
  gram_.resize(p, p);
  gram::CopyLower(gram_f_, gram_, team);
  const Index info = CholeskyLower(gram_, tiles_, team, pack_.data());
  if (info < 0) gram::CopyLower(gram_, gram_f_, team);
  diag_r_ = gram_.diagonal();
  if (info >= 0 || !diag_r_.allFinite() || !(diag_r_.minCoeff() > 0.0)) {
    diag_.mixed_fallback = "the Cholesky factorisation of the float Gram matrix broke down";
    return false;
  }
  const double rmax = diag_r_.maxCoeff(), rmin = diag_r_.minCoeff();
  out_.cond_estimate = rmax / rmin;
  if (!(out_.cond_estimate <= options_.auto_cond_limit)) {
    diag_.mixed_fallback = "cond_estimate above auto_cond_limit";
    return false;
  }
  const auto t2 = Clock::now();
  diag_.factor_s = std::chrono::duration<double>(t2 - t1).count();

  VectorXd& x = out_.theta;  // scaled solution until the end
  x.setZero();
  VectorXd& s = vec_p_;      // D⁻¹Φᵀ(y − ΦD⁻¹x); x = 0: from the first pass
  VectorXd& delta = vec_p2_;
  double previous = kInf;
  bool converged = false;
  for (int k = 0; k <= kMaxMixedCorrections; ++k) {
    if (k > 0) {
      delta = x.cwiseProduct(inv_d);
      gram::FusedNormalResidual(Phi, delta, y, rhs_, partial_, s, team);
      s.array() *= inv_d.array();
    }
    // δ = M⁻¹ s in float, s scaled to unit max-norm (no overflow or underflow in float).
    const double smax = s.cwiseAbs().maxCoeff();
    if (!(smax > 0.0)) {
      converged = smax == 0.0;  // the residual is orthogonal to range(Φ): x is the solution
      break;
    }
    vec_f_ = (s * (1.0 / smax)).cast<float>();
    CholeskySolveInPlace(gram_f_, vec_f_);
    delta = vec_f_.cast<double>() * smax;
    x += delta;
    if (k == 0) continue;
    const double xn = x.norm(), dn = delta.norm();
    const double eps_k = xn > 0.0 ? dn / xn : (dn > 0.0 ? kInf : 0.0);
    diag_.correction = eps_k;
    diag_.corrections = k;
    if (k == 1) diag_.first_correction = eps_k;
    if (!std::isfinite(eps_k)) break;
    const double contraction = k == 1 ? 1.0 : std::min(1.0, eps_k / previous);
    if (contraction * eps_k <= kConvergedCorrection) {
      converged = true;
      break;
    }
    // Stagnating or diverging (ε₁ itself is the contraction of x₀'s error: x = 0 had error 1).
    if ((k > 1 ? contraction : eps_k) > kMaxContraction) break;
    // Give up early once the measured contraction cannot reach the target in the steps left.
    if (k > 1 && eps_k * std::pow(contraction, kMaxMixedCorrections - k + 1) > kConvergedCorrection) break;
    previous = eps_k;
  }
  diag_.solve_s = std::chrono::duration<double>(Clock::now() - t2).count();
  if (!converged || !x.allFinite()) {
    diag_.mixed_fallback = "the mixed-precision corrections did not converge";
    return false;
  }
  x.array() *= inv_d.array();  // θ = D⁻¹ x
  out_.rank = static_cast<int>(p);
  out_.full_rank = true;
  return true;
}

// Past FactorGram there is no way back: Φ is overwritten (never reached by kAuto).
void LeastSquares::SolveCholQR2(MatrixXd& Phi, const VectorXd& y) {
  const Index p = Phi.cols();
  ThreadTeam* const team = Team();
  const VectorXd& inv_d = scale_;
  // A = Φ D⁻¹, Q₁ = A R₁⁻¹ = A L₁⁻ᵀ, in place.
  gram::ScaleColumns(Phi, inv_d, team);
  gram::SolveRightLowerTransposed(gram_, Phi, team, pack_.data());
  // Q₁ᵀQ₁ = R₂ᵀR₂.
  gram2_.resize(p, p);
  GramLower(Phi, gram2_, tiles_, team, pack_.data());
  // ‖Q₁ᵀQ₁ − I‖_F = ‖I − R₁⁻ᵀAᵀAR₁⁻¹‖_F is the contraction of the semi-normal corrections on the
  // same factor (≈ c u κ²): above kMaxContraction κ lies beyond what R₁ resolves, although
  // every pivot looked resolved, and CholeskyQR2 loses digits.
  double off = 0.0;
  for (Index j = 0; j < p; ++j)
    off += (gram2_(j, j) - 1.0) * (gram2_(j, j) - 1.0) + 2.0 * gram2_.col(j).tail(p - j - 1).squaredNorm();
  diag_.orthogonality = std::sqrt(off);
  if (!(diag_.orthogonality <= kMaxContraction)) {
    ReportUnresolved();
    return;
  }
  const Index info = CholeskyLower(gram2_, tiles_, team, pack_.data());
  if (info >= 0 || !gram2_.diagonal().allFinite()) {
    ReportUnresolved();  // not seen below the orthogonality bound
    return;
  }
  // diag(R) = diag(R₂) ∘ diag(R₁); the rank stays the one certified by R₁.
  diag_r_.array() *= gram2_.diagonal().array();
  out_.cond_estimate = diag_r_.maxCoeff() / diag_r_.minCoeff();
  // x = R₁⁻¹ (R₂ᵀR₂)⁻¹ Q₁ᵀ y.
  VectorXd& x = out_.theta;
  MultiplyTransposed(Phi, y, x, team);
  CholeskySolveInPlace(gram2_, x);
  gram_.triangularView<Eigen::Lower>().adjoint().solveInPlace(x);
  if (!x.allFinite()) {
    out_.full_rank = false;
    return;
  }
  x.array() *= inv_d.array();
}

LstsqResult SolveLeastSquares(MatrixXd& Phi, const VectorXd& y, LstsqSolver solver) {
  const double flops = static_cast<double>(Phi.rows()) * static_cast<double>(Phi.cols()) *
                       static_cast<double>(Phi.cols());
  LstsqOptions options;
  if (flops < 1e9) options.threads = 1;  // θ is the same for any team size
  LeastSquares ls(options);
  LstsqResult out = ls.Solve(Phi, y, solver);
  if (!out.full_rank) out.theta.resize(0);
  return out;
}

}  // namespace epinet
