// The least-squares solve of the Bellman regression Φθ ≈ c (paper §II; docs/method.md §2):
//
//     θ = argmin ‖Φθ − y‖₂,   Φ ∈ R^{T×p} (T ≥ p for a full-rank problem),  y ∈ R^T,
//     p = (n'+n)(n'+n+1)/2.
//
// Every solver first equilibrates the columns, A = Φ D⁻¹, D = diag(‖φ_j‖₂) (a zero or
// non-finite norm is replaced by 1), solves min ‖A x − y‖ and returns θ = D⁻¹ x. The features
// of positions, velocities, network states and inputs differ by orders of magnitude; after
// equilibration the regressions of the paper's plants have condition estimates of a few hundred.
//
// Solvers (names as parsed by ParseLstsqSolver; docs/method.md §2, "Solving it"):
//
//  "qr"        Householder QR, A = QR, x = R⁻¹Qᵀy (Eigen's blocked HouseholderQR, in place).
//              Backward stable; 2Tp² − 2p³/3 flops, half of them in matrix-vector panel work.
//  "colpiv_qr" Householder QR with column pivoting (rank revealing), AΠ = QR.
//  "normal"    Normal equations through LDLᵀ of AᵀA. Error ≈ u κ(A)²: for comparison only.
//  "csne"      Corrected semi-normal equations (Björck 1987) on the Cholesky factor of the
//              Gram matrix (below): Tp² + p³/3 flops, almost all of them in a symmetric rank-k
//              update and a Cholesky factorisation (matrix-matrix work) on the object's thread
//              team. Φ is only read.
//  "cholqr2"   CholeskyQR2 (Fukaya, Nakatsukasa et al. 2014) from the same first factor:
//              Q₁ = A R₁⁻¹, Q₁ᵀQ₁ = R₂ᵀR₂, R = R₂R₁; 3Tp² + 2p³/3 flops, Φ is overwritten.
//  "mixed"     Mixed precision (docs/method.md §2): the Gram matrix of fl₃₂(Φ D⁻¹) in float
//              (twice the double rate), its Cholesky factor R in double, and the semi-normal
//              corrections below with M = RᵀR (R rounded to float for the triangular solves);
//              the residuals come from the untouched double Φ, so the result is the corrected
//              semi-normal one. It contracts by ≈ c u₃₂ κ² per step (0.01–0.02 at n = 20), so it
//              needs more corrections (≤ kMaxMixedCorrections); where the factor breaks down or
//              the corrections do not converge it continues as "csne" (used = kCSNE).
//  "auto"      "mixed" from p ≥ LstsqOptions::mixed_min_unknowns on where the previous solve
//              of the same workspace predicts that its refinement contracts fast (the mixed
//              outlook, below), else (or when it does not converge) "csne" when its factor and
//              its corrections certify the result (below), otherwise "qr" on the same Φ, bit
//              for bit.
//
// The mixed outlook. A mixed attempt that fails costs its float Gram matrix and factor (≈ 0.7 of
// a csne solve) for nothing, and one that needs many corrections is slower than csne; on the
// learner's regressions both happen (n = 20: the first regression from W0 = 0 breaks the float
// factor, and near convergence ρ reaches 0.03…0.3). Both methods measure κ²: csne's first
// correction is ε₁ ≈ c u₆₄ κ², the mixed contraction ρ ≈ c' u₃₂ κ², so after a csne solve the
// workspace predicts ρ̂ = (u₃₂/u₆₄) ε₁ = 2²⁹ ε₁ for the next regression (measured ρ/ε₁ = 2e8…2.5e9
// on the learner's n = 20 regressions), after a mixed one ρ̂ = its own ε₁, and after anything
// else (QR, a failure, a new workspace or Reserve) ρ̂ = ∞. "auto" tries "mixed" only while
// ρ̂ ≤ kMixedOutlookLimit. The rule depends on the data only (not on timings or threads), so a
// run's sequence of solvers, and its θ, are reproducible; `used` records which one ran.
//
// The Gram-matrix methods. With G = ΦᵀΦ (one symmetric rank-k update) and D² = diag(G):
//
//     G_s = D⁻¹ G D⁻¹ = AᵀA = RᵀR     (Cholesky; R upper triangular, R_ii > 0).
//
// In exact arithmetic R is the R factor of the Householder QR of A up to the signs of its rows,
// so rank and condition come from diag(R) as for "qr". The semi-normal equations are
//     x₀ = R⁻¹R⁻ᵀ D⁻¹Φᵀy,   r = y − ΦD⁻¹x_{k−1},   δ_k = R⁻¹R⁻ᵀ D⁻¹Φᵀr,   x_k = x_{k−1} + δ_k.
// x₀ has error ≈ c u κ², each correction contracts it by ρ ≈ c u κ² down to the level c u κ of
// a backward-stable method (the rounding error of r). The corrections measure themselves:
// ε_k = ‖δ_k‖/‖x_k‖ estimates the error of x_{k−1} and ρ̂ = ε_k/ε_{k−1} the contraction; the
// iteration has converged once ρ̂ ε_k ≤ kConvergedCorrection (ρ̂ := 1 for k = 1) and has failed
// once ρ̂ > kMaxContraction. The paper's regressions give ε₁ ≈ 1e-8…1e-6, ε₂ ≈ 1e-14…1e-12.
//
// Rank and condition. "qr", "colpiv_qr", "normal": rank = #{i : |R_ii| > max|R_jj| · max(T,p) ε}
// (ε = 2⁻⁵²), cond_estimate = max|R_ii| / min|R_ii|, full_rank = (T ≥ p) ∧ (rank = p). A Cholesky
// factor of the Gram matrix resolves R_ii only down to ≈ max R_jj · √(max(T,p) ε), so "csne" and
// "cholqr2" count a pivot towards the rank only above that level (pivots after a breakdown count
// as 0). A rank-deficient Φ (T < p, a zero column, an input that is a linear function of the
// state as with exploration σ² = 0) gives a breakdown or an unresolved pivot: full_rank = false.
// The diagonal ratio can underestimate κ (a Kahan-like R): then the semi-normal corrections do
// not converge, and CholeskyQR2's Q₁ is far from orthonormal (‖Q₁ᵀQ₁ − I‖_F, the same c u κ²,
// above kMaxContraction); an explicitly chosen "csne" or "cholqr2" (and "mixed" once it has
// continued as "csne") then reports full_rank = false with rank = p − 1 (at least one direction
// lies below the method's resolution) instead of a θ that has lost its digits. "normal" makes
// no rank claim: the √ of its LDLᵀ pivots sits near √ε for a dependent column, above its
// threshold (it is for comparison only). The Gram-matrix solvers need T ≥ p; for T < p (or
// p = 0) they run "qr" (used = kQR).
//
// "auto" keeps the semi-normal result only if T ≥ p, the Cholesky factorisation succeeds with
// finite pivots that are all resolved, cond_estimate ≤ LstsqOptions::auto_cond_limit (1e5:
// u κ² ≈ 1e-6, well inside the method's domain) and the corrections converge; otherwise it runs
// "qr" on the untouched Φ. The diagonal ratio can underestimate κ, but then the corrections do
// not contract and the fallback is taken: digits are never lost silently.
//
// Threads. The Gram-matrix kernels (gram_kernels.h) run on a ThreadTeam (core/thread_team.h)
// owned by the LeastSquares object. Every kernel splits its result into blocks whose layout
// depends only on (T, p) and computes each block with one sequential Eigen call, so θ is
// bit-identical for any number of threads. The calling thread takes part and never waits for a helper that has not started a
// block (a helper descheduled by other load costs only its help). Eigen itself stays sequential.
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

namespace epinet {

class ThreadTeam;
namespace gram {
struct Tile;
struct PackSpace;
}  // namespace gram

enum class LstsqSolver { kAuto, kQR, kColPivQR, kCSNE, kCholQR2, kNormal, kMixed };

// The one table of the solvers: each one's name (configs, JSON, iterations.csv), enum value and a
// one-line description (help texts), in the order of the enum. ParseLstsqSolver, ToString and
// LstsqSolverNames read it.
struct LstsqSolverInfo {
  LstsqSolver solver;
  const char* name;
  const char* description;
};
const std::vector<LstsqSolverInfo>& LstsqSolverTable();
const char* ToString(LstsqSolver s);
// @throws std::invalid_argument naming the value and the accepted names.
LstsqSolver ParseLstsqSolver(const std::string& name);
// Every name in table order, joined: "auto, qr, colpiv_qr, csne, cholqr2, normal, mixed" by
// default, "auto | qr | …" with " | " (for messages, help texts and docs).
std::string LstsqSolverNames(const std::string& separator = ", ");

struct LstsqResult {
  Eigen::VectorXd theta;       // p (LeastSquares::Solve: NaN when !full_rank)
  int rank = 0;                // numerical rank (see above for each solver)
  double cond_estimate = 0.0;  // max R_ii / min R_ii of the equilibrated Φ (inf if min = 0)
  bool full_rank = false;      // T ≥ p and rank = p: θ is the unique solution
  LstsqSolver used = LstsqSolver::kQR;  // the solver that produced θ (kAuto resolves to one)
};

struct LstsqOptions {
  // kAuto keeps the semi-normal result only while max R_ii / min R_ii ≤ this.
  double auto_cond_limit = 1e5;
  // kAuto tries the mixed-precision path only from this many unknowns on: below it the Gram
  // matrix costs little (p = 300: 1 ms), and the paper's n = 10 regressions are mostly too
  // ill-conditioned for a float factor (its corrections do not contract), so auto stays "csne".
  long mixed_min_unknowns = 512;
  // Threads of the team, the caller included; 0 = the calling thread's default
  // (ScopedLstsqThreads), else $OMP_NUM_THREADS if set, else the number of cores.
  // θ does not depend on it.
  int threads = 0;
};

// Sets the default of LstsqOptions::threads for LeastSquares objects created on this thread
// while it lives (0 restores the automatic choice). For callers that already run several solves
// in parallel, e.g. one learner run per worker thread: ScopedLstsqThreads one(1).
class ScopedLstsqThreads {
 public:
  explicit ScopedLstsqThreads(int threads);
  ~ScopedLstsqThreads();
  ScopedLstsqThreads(const ScopedLstsqThreads&) = delete;
  ScopedLstsqThreads& operator=(const ScopedLstsqThreads&) = delete;

 private:
  int previous_;
};

// Convergence of the semi-normal corrections (see above).
inline constexpr double kConvergedCorrection = 1e-14;
inline constexpr double kMaxContraction = 0.25;
// The mixed-precision refinement stops after this many corrections (or earlier, once the measured
// contraction shows it cannot reach kConvergedCorrection within them).
inline constexpr int kMaxMixedCorrections = 16;
// "auto" tries the mixed path while the predicted contraction ρ̂ (the mixed outlook above) is at
// most this: ≈ 8 corrections to kConvergedCorrection, the break-even against csne at n = 20
// (float Gram matrix + factor 17 ms against 23 ms in double, a correction 0.7 ms).
inline constexpr double kMixedOutlookLimit = 0.02;
// u₃₂ / u₆₄: csne's first correction scaled to the mixed contraction it predicts.
inline constexpr double kMixedOverDoubleRounding = 536870912.0;  // 2²⁹

// What the last Solve did, for logs, tests and benchmarks.
struct LstsqDiagnostics {
  int corrections = 0;             // semi-normal correction steps applied
  double first_correction = -1.0;  // ‖δ₁‖/‖x₁‖ (≈ error of the normal equations); −1: none
  double correction = -1.0;        // ‖δ‖/‖x‖ of the last correction; −1 if none was applied
  const char* fallback = "";       // why kAuto fell back to QR ("" if it did not)
  const char* mixed_fallback = "";  // why kAuto / kMixed left the mixed-precision path ("" if not)
  double orthogonality = -1.0;      // cholqr2: ‖Q₁ᵀQ₁ − I‖_F (≈ c u κ²); −1 if Q₁ was not formed
  // Wall time of the phases of a Gram-matrix solve (s): G = ΦᵀΦ and its scaling, the Cholesky
  // factorisation, the solves and corrections (or CholeskyQR2's second pass).
  double gram_s = 0.0, factor_s = 0.0, solve_s = 0.0;
};

// A least-squares solver that owns its workspace: after the first solve of a given (T, p) (or
// after Reserve) it allocates no O(Tp) or O(p²) storage again, and auto, csne, mixed and cholqr2
// allocate nothing at all: the packing buffers of their product kernels belong to the workspace
// too, one set per thread of the team (memory fresh from the system costs a page fault per
// 4 KiB on first touch; see gram_kernels.h). qr's and normal's Eigen kernels take their own
// blocks, and colpiv_qr allocates O(p) vectors.
class LeastSquares {
 public:
  explicit LeastSquares(LstsqOptions options = {});
  ~LeastSquares();
  LeastSquares(LeastSquares&&) noexcept;
  LeastSquares& operator=(LeastSquares&&) noexcept;

  // Solves Φθ ≈ y. Φ (T × p) may be overwritten: qr, colpiv_qr and normal equilibrate it in
  // place (qr also factorises it), cholqr2 turns it into Q₁; csne only reads it (so auto leaves
  // it intact unless it falls back to qr). The reference stays valid until the next Solve.
  // @throws std::invalid_argument if y.size() != Φ.rows().
  const LstsqResult& Solve(Eigen::MatrixXd& Phi, const Eigen::VectorXd& y, LstsqSolver solver);

  // Sizes and touches the workspace for T × p problems of `solver` and starts the thread team,
  // so that the first Solve costs what later ones do. Optional.
  void Reserve(Eigen::Index T, Eigen::Index p, LstsqSolver solver = LstsqSolver::kAuto);

  // The mixed outlook ρ̂ the next kAuto solve will use (∞: none; see the top of this file).
  double mixed_outlook() const { return mixed_outlook_; }

  const LstsqOptions& options() const { return options_; }
  int threads() const { return threads_; }  // size of the thread team (1: none)
  const LstsqDiagnostics& diagnostics() const { return diag_; }

 private:
  void Equilibrate(Eigen::MatrixXd& Phi);
  void SolveQR(Eigen::MatrixXd& Phi, const Eigen::VectorXd& y);
  void SolveColPivQR(Eigen::MatrixXd& Phi, const Eigen::VectorXd& y);
  void SolveNormal(Eigen::MatrixXd& Phi, const Eigen::VectorXd& y);
  // Gram-matrix method; returns false (leaving Φ intact) where kAuto must fall back.
  bool SolveGram(Eigen::MatrixXd& Phi, const Eigen::VectorXd& y, bool cholqr2, bool automatic);
  bool SolveSemiNormal(const Eigen::MatrixXd& Phi, const Eigen::VectorXd& y, bool automatic);
  // Mixed-precision method; returns false (Φ intact) where the double Gram path must take over.
  bool SolveMixed(const Eigen::MatrixXd& Phi, const Eigen::VectorXd& y);
  void SolveCholQR2(Eigen::MatrixXd& Phi, const Eigen::VectorXd& y);
  void FinishFromDiagonal(Eigen::Index T, Eigen::Index p);
  void ReportUnresolved();
  bool FactorGram(Eigen::Index T, Eigen::Index p, bool automatic);
  ThreadTeam* Team();  // nullptr when one thread
  void ReservePacking(Eigen::Index T, Eigen::Index p, bool in_float, bool cholqr2);

  LstsqOptions options_;
  int threads_ = 1;
  std::unique_ptr<ThreadTeam> team_;  // created on the first parallel solve
  LstsqResult out_;
  LstsqDiagnostics diag_;
  double mixed_outlook_;        // ρ̂ for the next kAuto solve
  Eigen::VectorXd scale_;       // D (p); 1/D on the Gram-matrix path
  Eigen::VectorXd diag_r_;      // |R_ii| (p)
  Eigen::VectorXd hcoeffs_;     // Householder coefficients (p)
  Eigen::RowVectorXd qr_temp_;  // QR work row (p)
  Eigen::VectorXd rhs_;         // T: Qᵀy, residual r
  Eigen::VectorXd vec_p_;       // p: right-hand sides and corrections
  Eigen::VectorXd vec_p2_;      // p
  Eigen::MatrixXd gram_;        // p × p: G, its Cholesky factor (lower); normal: G
  Eigen::MatrixXd gram2_;       // p × p: CholeskyQR2's second Gram matrix
  Eigen::MatrixXf af_;          // T × p: fl₃₂(Φ D⁻¹) (mixed)
  Eigen::MatrixXf gram_f_;      // p × p: its Gram matrix and Cholesky factor (lower, float)
  Eigen::VectorXf vec_f_;       // p: float right-hand side
  Eigen::MatrixXd partial_;     // p × chunks: partial sums of the fused pass
  std::vector<gram::Tile> tiles_;      // task list of the current parallel step
  std::vector<gram::PackSpace> pack_;  // per team slot: the product kernels' packing
  struct {
    Eigen::Index T = -1, p = -1;
    bool in_float = false, cholqr2 = false;
  } packed_;  // the problem pack_ is sized for
  std::unique_ptr<Eigen::LDLT<Eigen::MatrixXd>> ldlt_;  // normal
};

// A one-off solve with a fresh workspace and the original semantics (θ is empty when
// !full_rank). Runs on one thread below ~1e9 flops, where starting a team does not pay.
LstsqResult SolveLeastSquares(Eigen::MatrixXd& Phi, const Eigen::VectorXd& y, LstsqSolver solver);

}  // namespace epinet
