// The claims the learner rests on (docs/method.md §2, "Solving it"), for every solver name: a
// regression that is rank deficient — exactly (a repeated column, T < p) or numerically (below
// the solver's resolution) — is reported as such and its θ is never handed out; column
// equilibration makes the solve blind to the scale of Φ's columns; the solution is as accurate
// as Householder QR's; a solver that leaves its fast path says why and gives the result of the
// solver it continues with. Each solver either meets a claim or the test says why it does not
// make it (`normal`, the normal equations, is for comparison only: its LDLᵀ pivots resolve the
// rank only to √ε, and its error grows like u κ²). At the learner level every solver ends a run
// on a rank-deficient episode with `rank_deficient`, never `converged`.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <ostream>
#include <random>
#include <string>

#include "epinet/jobs/learn_job.h"
#include "epinet/learning/least_squares.h"
#include "learning/least_squares_oracle.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/settings.h"

namespace epinet {

// Parameterised tests print a solver table row by its name.
void PrintTo(const LstsqSolverInfo& info, std::ostream* os) { *os << info.name; }

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// What each solver claims, and where it does not make a claim, why.
struct Claims {
  LstsqSolver solver;
  // (a), (b) Rank: the solver's own decision reports a repeated column and a rounding-level
  // combination of columns with T ≥ p ("" = claimed; else why not).
  const char* no_rank_claim;
  // (b) A dependence below the Gram matrix's resolution (angle 2e-6, T = 1e5): kGram solvers
  // report it rank deficient from a factor that succeeded; kHouseholder ones resolve it (their
  // threshold is max(T,p) ε), as `auto` does through its fallback to qr.
  enum Resolution { kGram, kHouseholder, kNone } resolution;
  // (d) As accurate as Householder QR ("" = claimed).
  const char* no_accuracy_claim;
  // (e) Where the solver leaves its own path: on which problem, for which solver, and where the
  // reason is recorded.
  enum Fallback { kNoFallback, kAutoToQR, kMixedToCSNE, kWideToQR } fallback;
};

constexpr const char* kNormalRank =
    "normal is for comparison only: the √ of its LDLᵀ pivots sits near √ε for a dependent column, "
    "above the threshold max(T,p) ε max R_jj, so it does not see the rank (docs/method.md §2)";
constexpr const char* kNormalAccuracy =
    "normal is for comparison only: its error grows like u κ², not u κ (docs/method.md §2)";

const Claims kClaims[] = {
    {LstsqSolver::kAuto, "", Claims::kHouseholder, "", Claims::kAutoToQR},
    {LstsqSolver::kQR, "", Claims::kHouseholder, "", Claims::kNoFallback},
    {LstsqSolver::kColPivQR, "", Claims::kHouseholder, "", Claims::kNoFallback},
    {LstsqSolver::kCSNE, "", Claims::kGram, "", Claims::kWideToQR},
    {LstsqSolver::kCholQR2, "", Claims::kGram, "", Claims::kWideToQR},
    {LstsqSolver::kNormal, kNormalRank, Claims::kNone, kNormalAccuracy, Claims::kNoFallback},
    {LstsqSolver::kMixed, "", Claims::kGram, "", Claims::kMixedToCSNE},
};

const Claims& ClaimsOf(LstsqSolver s) {
  for (const Claims& c : kClaims)
    if (c.solver == s) return c;
  throw std::logic_error(std::string("no claims listed for solver ") + ToString(s));
}

MatrixXd Gaussian(int rows, int cols, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  MatrixXd M(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) M(i, j) = g(rng);
  return M;
}

// T × p, singular values κ^{-i/(p−1)} (κ(A) ≈ κ after equilibration), columns scaled over
// `decades` decades, y = Φθ* + noise.
struct Problem {
  MatrixXd Phi;
  VectorXd y;
};
Problem Synthetic(int T, int p, double kappa, double decades, unsigned seed) {
  const MatrixXd U = Gaussian(T, p, seed).householderQr().householderQ() * MatrixXd::Identity(T, p);
  const MatrixXd V = Gaussian(p, p, seed + 1).householderQr().householderQ() * MatrixXd::Identity(p, p);
  VectorXd sigma(p), scale(p);
  for (int i = 0; i < p; ++i) sigma(i) = std::pow(kappa, -static_cast<double>(i) / (p - 1));
  for (int j = 0; j < p; ++j) scale(j) = std::pow(10.0, decades * (((j * 7) % p) / (p - 1.0) - 0.5));
  Problem pr;
  pr.Phi = U * sigma.asDiagonal() * V.transpose() * scale.asDiagonal();
  pr.y = pr.Phi * Gaussian(p, 1, seed + 2) + 1e-3 * Gaussian(T, 1, seed + 3);
  return pr;
}

// The extended-precision oracle (least_squares_oracle.h).
VectorXd Oracle(const MatrixXd& Phi, const VectorXd& y) { return testing::LongDoubleLeastSquares(Phi, y); }
double RelErr(const VectorXd& a, const VectorXd& b) { return (a - b).norm() / b.norm(); }
bool SameBits(const VectorXd& a, const VectorXd& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

// A fresh one-thread workspace solves Φ (a copy: some solvers overwrite it).
struct Solved {
  LstsqResult result;
  LstsqDiagnostics diagnostics;
};
Solved SolveCopy(const MatrixXd& Phi, const VectorXd& y, LstsqSolver solver) {
  LstsqOptions o;
  o.threads = 1;
  LeastSquares ls(o);
  MatrixXd A = Phi;
  Solved s{ls.Solve(A, y, solver), ls.diagnostics()};
  return s;
}

class SolverClaims : public ::testing::TestWithParam<LstsqSolverInfo> {
 protected:
  LstsqSolver solver() const { return GetParam().solver; }
  const Claims& claims() const { return ClaimsOf(solver()); }
};

std::string SolverName(const ::testing::TestParamInfo<LstsqSolverInfo>& info) { return info.param.name; }

// ---- (a) Exact rank deficiency ----------------------------------------------------------------

// T ≥ p and the last column a badly scaled copy of another (a feature that does not vary on its
// own): rank p − 1, not full rank, no θ.
TEST_P(SolverClaims, RepeatedColumnIsRankDeficient) {
  if (*claims().no_rank_claim) GTEST_SKIP() << claims().no_rank_claim;
  const int T = 120, p = 10;
  MatrixXd Phi = Gaussian(T, p, 11);
  Phi.col(p - 1) = 1e4 * Phi.col(2);
  const Solved s = SolveCopy(Phi, Gaussian(T, 1, 12), solver());
  EXPECT_FALSE(s.result.full_rank);
  EXPECT_EQ(s.result.rank, p - 1);
  EXPECT_TRUE(s.result.theta.array().isNaN().all());
}

// Fewer rows than unknowns is never full rank, whatever the numbers.
TEST_P(SolverClaims, FewerRowsThanUnknownsIsNeverFullRank) {
  const int p = 10;
  const Solved s = SolveCopy(Gaussian(p - 2, p, 13), Gaussian(p - 2, 1, 14), solver());
  EXPECT_FALSE(s.result.full_rank);
  EXPECT_TRUE(s.result.theta.array().isNaN().all());
}

// The one-off function hands out no θ for a rank-deficient regression.
TEST_P(SolverClaims, OneOffSolveGivesNoTheta) {
  const int p = 10;
  MatrixXd Phi = Gaussian(p - 1, p, 15);
  EXPECT_EQ(SolveLeastSquares(Phi, Gaussian(p - 1, 1, 16), solver()).theta.size(), 0);
}

// ---- (b) Numerical rank deficiency -----------------------------------------------------------

// The last column a combination of two others, exact up to the rounding of forming it.
TEST_P(SolverClaims, RoundingLevelCombinationIsRankDeficient) {
  if (*claims().no_rank_claim) GTEST_SKIP() << claims().no_rank_claim;
  const int T = 120, p = 10;
  MatrixXd Phi = Gaussian(T, p, 17);
  Phi.col(p - 1) = 1e4 * (Phi.col(0) - 3.0 * Phi.col(4));
  const Solved s = SolveCopy(Phi, Gaussian(T, 1, 18), solver());
  EXPECT_FALSE(s.result.full_rank);
  EXPECT_EQ(s.result.rank, p - 1);
}

// The last column equals another plus noise at 2e-6 of its norm, T = 100000: the Schur
// complement 4e-12 is resolved by the Cholesky factorisation (it succeeds, every pivot positive),
// but the pivot 2e-6 lies below the Gram matrix's resolution √(max(T,p) ε) ≈ 4.7e-6. κ ≈ 5e5 is
// small enough for the semi-normal corrections to converge (c u κ² ≈ 1e-4) and for Q₁ to be
// nearly orthonormal, so the rank check alone stands between a Gram solver and a full-rank
// answer. (At an angle of 1e-9 the Schur complement 1e-18 drowns in rounding and the
// factorisation breaks down instead, as for an exact copy.) y is consistent up to 1e-10, so QR's
// error stays near c u κ (no κ² ‖r‖ term).
const Problem& NearlyDependent() {
  static const Problem pr = [] {
    const int T = 100000, p = 10;
    Problem r{Gaussian(T, p, 19), VectorXd()};
    VectorXd noise = Gaussian(T, 1, 21);
    noise /= noise.norm();
    r.Phi.col(p - 1) = r.Phi.col(2) + 2e-6 * r.Phi.col(2).norm() * noise;
    r.y = r.Phi * Gaussian(p, 1, 22) + 1e-10 * Gaussian(T, 1, 20);
    return r;
  }();
  return pr;
}

// A Gram-matrix solver never accepts an unresolved pivot, also when the factor succeeded.
TEST_P(SolverClaims, UnresolvedGramPivotIsRankDeficient) {
  if (claims().resolution != Claims::kGram)
    GTEST_SKIP() << "decides the rank from Householder R (next test) or makes no rank claim";
  const Problem& pr = NearlyDependent();
  const Solved s = SolveCopy(pr.Phi, pr.y, solver());
  ASSERT_TRUE(std::isfinite(s.result.cond_estimate)) << "the double factorisation succeeded";
  EXPECT_FALSE(s.result.full_rank);
  EXPECT_EQ(s.result.rank, pr.Phi.cols() - 1);
  EXPECT_TRUE(s.result.theta.array().isNaN().all());
}

// Householder QR resolves the same Φ (κ ≈ 5e5 is well within its threshold max(T,p) ε), as
// `auto` does through its fallback; θ then has the error c u κ of a backward-stable method.
TEST_P(SolverClaims, HouseholderResolvesWhatTheGramMatrixCannot) {
  if (claims().resolution != Claims::kHouseholder)
    GTEST_SKIP() << "a Gram-matrix solver (previous test) or no rank claim";
  const Problem& pr = NearlyDependent();
  const Solved s = SolveCopy(pr.Phi, pr.y, solver());
  ASSERT_TRUE(s.result.full_rank);
  EXPECT_EQ(s.result.rank, pr.Phi.cols());
  EXPECT_GT(s.result.cond_estimate, 1e5);
  EXPECT_LT(RelErr(s.result.theta, Oracle(pr.Phi, pr.y)), 1e-8);
}

// Φ = Q K, Q orthonormal, K the Kahan matrix (K_ii = sⁱ, K_ij = −c sⁱ for j > i; s = sin 1.2,
// c = cos 1.2, p = 60): the diagonal of R — the Cholesky factor's as Householder QR's — gives
// cond_estimate ≈ 64, but κ ≈ 2e10, far beyond the Gram matrix's resolution; every pivot looks
// resolved and the factorisation succeeds. (Without their own measure of κ, csne would return θ
// with a relative error of 2.9 and cholqr2 one of 3e-6 here, both as full rank.)
Problem KahanLike() {
  const int T = 200, p = 60;
  const double s = std::sin(1.2), c = std::cos(1.2);
  MatrixXd K = MatrixXd::Zero(p, p);
  for (int i = 0; i < p; ++i) {
    K(i, i) = std::pow(s, i);
    for (int j = i + 1; j < p; ++j) K(i, j) = -c * std::pow(s, i);
  }
  const MatrixXd Q = Gaussian(T, p, 1).householderQr().householderQ() * MatrixXd::Identity(T, p);
  Problem pr{Q * K, VectorXd()};
  pr.y = pr.Phi * Gaussian(p, 1, 2) + 1e-10 * Gaussian(T, 1, 3);
  return pr;
}

// A Gram-matrix solver measures the κ its diagonal hides — csne by corrections that do not
// converge, cholqr2 by ‖Q₁ᵀQ₁ − I‖ — and reports the regression rank deficient.
TEST_P(SolverClaims, DiagonalThatHidesKappaIsRankDeficient) {
  if (claims().resolution != Claims::kGram)
    GTEST_SKIP() << "Householder QR is backward stable whatever its diagonal says, or no rank claim";
  const Problem pr = KahanLike();
  const Solved s = SolveCopy(pr.Phi, pr.y, solver());
  ASSERT_LT(s.result.cond_estimate, 1e3) << "the diagonal hides κ";
  EXPECT_FALSE(s.result.full_rank);
  EXPECT_EQ(s.result.rank, pr.Phi.cols() - 1);
  EXPECT_TRUE(s.result.theta.array().isNaN().all());
}

// `auto` sees the same through its corrections, says so and gives qr's result bit for bit.
TEST(SolverClaimsAuto, CorrectionsThatDoNotConvergeLeaveForQR) {
  const Problem pr = KahanLike();
  const Solved au = SolveCopy(pr.Phi, pr.y, LstsqSolver::kAuto);
  const Solved qr = SolveCopy(pr.Phi, pr.y, LstsqSolver::kQR);
  EXPECT_EQ(au.result.used, LstsqSolver::kQR);
  EXPECT_STREQ(au.diagnostics.fallback, "the semi-normal corrections did not converge");
  EXPECT_TRUE(SameBits(au.result.theta, qr.result.theta));
}

// ---- (c) Equilibration -----------------------------------------------------------------------

// Two unit columns at a small angle: Φ = [e1, e1 + δ e2] / norms. After equilibration diag(R) is
// (1, δ/√(1+δ²)), so the condition estimate is √(1+δ²)/δ whatever the columns' scale (the
// mixed path's float factor to float rounding).
TEST_P(SolverClaims, ConditionEstimateIsThatOfTheEquilibratedColumns) {
  const double delta = 1e-3;
  const double expected = std::sqrt(1.0 + delta * delta) / delta;
  MatrixXd Phi0 = MatrixXd::Zero(4, 2);
  Phi0(0, 0) = 1.0;
  Phi0(0, 1) = 1.0;
  Phi0(1, 1) = delta;
  // The mixed path's factor comes from the float Gram matrix: its pivot δ² = 1e-6 carries float
  // rounding (measured 2.4 %).
  const double tol = solver() == LstsqSolver::kMixed ? 0.05 : (solver() == LstsqSolver::kNormal ? 1e-6 : 1e-9);
  for (double s : {1.0, 1e-6, 1e6}) {
    MatrixXd Phi = Phi0;
    Phi.col(0) *= 1.0 / s;
    Phi.col(1) *= s;
    const Solved r = SolveCopy(Phi, Phi0 * Eigen::Vector2d(0.7, -1.3), solver());
    EXPECT_NEAR(r.result.cond_estimate / expected, 1.0, tol) << "second column scaled by " << s;
  }
}

// A well-conditioned regression with columns scaled over 12 decades has the same rank, condition
// estimate and (scaled back) θ as the unscaled one.
struct Scaled {
  Problem well;
  VectorXd d;  // Φ_bad = Φ_well diag(d)
};
const Scaled& BadlyScaled() {
  static const Scaled s = [] {
    Scaled r;
    r.well = Synthetic(90, 15, 10.0, 0.0, 7);
    r.d.resize(15);
    for (int j = 0; j < 15; ++j) r.d(j) = std::pow(10.0, -6.0 + 12.0 * ((j * 4) % 15) / 14.0);
    return r;
  }();
  return s;
}

TEST_P(SolverClaims, BadlyScaledColumnsKeepTheRank) {
  const Scaled& s = BadlyScaled();
  const Solved bad = SolveCopy(s.well.Phi * s.d.asDiagonal(), s.well.y, solver());
  EXPECT_TRUE(bad.result.full_rank);
  EXPECT_EQ(bad.result.rank, 15);
}

TEST_P(SolverClaims, BadlyScaledColumnsKeepTheConditionEstimate) {
  const Scaled& s = BadlyScaled();
  const Solved well = SolveCopy(s.well.Phi, s.well.y, solver());
  const Solved bad = SolveCopy(s.well.Phi * s.d.asDiagonal(), s.well.y, solver());
  // After equilibration every column has unit norm, so a pivoting factorisation breaks ties by
  // rounding, which differs between the two problems and between CPUs (-march=native): the normal
  // equations' pivoted LDLᵀ may pick its pivots in another order (measured 13 %), and so may
  // column-pivoting QR (0 on the build machine, 2.3 % on the CI machine). A missed
  // equilibration would move the estimate by 12 decades. The float factor rounds in float.
  const bool pivots = solver() == LstsqSolver::kNormal || solver() == LstsqSolver::kColPivQR;
  const double tol = pivots ? 0.25 : (solver() == LstsqSolver::kMixed ? 1e-4 : 1e-9);
  EXPECT_NEAR(bad.result.cond_estimate / well.result.cond_estimate, 1.0, tol);
  EXPECT_LT(well.result.cond_estimate, 100.0);
}

TEST_P(SolverClaims, BadlyScaledColumnsGiveTheScaledSolution) {
  const Scaled& s = BadlyScaled();
  const Solved well = SolveCopy(s.well.Phi, s.well.y, solver());
  const Solved bad = SolveCopy(s.well.Phi * s.d.asDiagonal(), s.well.y, solver());
  // θ of the scaled problem is D⁻¹ θ of the unscaled one, component by component.
  EXPECT_LT(RelErr(bad.result.theta.cwiseProduct(s.d), well.result.theta), 1e-12);
}

// ---- (d) Accuracy ----------------------------------------------------------------------------

// κ = 1e3, columns over 8 decades: the error against the long-double oracle is that of a
// backward-stable method, within 10× Householder QR's or below 100 u κ (measured on three
// seeds: qr 9e-12…6e-11, every other solver 3e-12…9e-11).
TEST_P(SolverClaims, AsAccurateAsHouseholderQR) {
  if (*claims().no_accuracy_claim) GTEST_SKIP() << claims().no_accuracy_claim;
  const double kappa = 1e3;
  const Problem pr = Synthetic(300, 40, kappa, 8.0, 23);
  const VectorXd x = Oracle(pr.Phi, pr.y);
  const double qr = RelErr(SolveCopy(pr.Phi, pr.y, LstsqSolver::kQR).result.theta, x);
  const Solved s = SolveCopy(pr.Phi, pr.y, solver());
  ASSERT_TRUE(s.result.full_rank);
  const double bound = std::max(10 * qr, 100 * std::numeric_limits<double>::epsilon() * kappa);
  EXPECT_LT(RelErr(s.result.theta, x), bound) << "qr's error " << qr;
}

// `normal` claims only its own bound, c u κ² (measured 5e-8…8e-8 here, against QR's 1e-11).
TEST(SolverClaimsNormal, WithinTheSquaredConditionBound) {
  const double kappa = 1e3;
  const Problem pr = Synthetic(300, 40, kappa, 8.0, 23);
  const Solved s = SolveCopy(pr.Phi, pr.y, LstsqSolver::kNormal);
  ASSERT_TRUE(s.result.full_rank);
  EXPECT_LT(RelErr(s.result.theta, Oracle(pr.Phi, pr.y)), 1e3 * std::numeric_limits<double>::epsilon() * kappa * kappa);
}

// ---- (e) Fallbacks ---------------------------------------------------------------------------

// The problem that makes the solver leave its path: `auto` leaves the Gram matrix for κ = 1e7
// (cond_estimate above auto_cond_limit); `mixed` leaves the float factor for κ = 5e4 (u₃₂ κ² ≫
// 1); csne and cholqr2 leave for qr only when T < p.
Problem FallbackTrigger(Claims::Fallback f) {
  switch (f) {
    case Claims::kAutoToQR: return Synthetic(300, 80, 1e7, 6.0, 3);
    case Claims::kMixedToCSNE: return Synthetic(400, 100, 5e4, 6.0, 11);
    case Claims::kWideToQR: return Problem{Gaussian(8, 10, 29), Gaussian(8, 1, 30)};
    case Claims::kNoFallback: break;
  }
  return Synthetic(300, 80, 1e7, 6.0, 3);  // ill-conditioned: no reason to leave either
}
LstsqSolver FallbackTarget(Claims::Fallback f, LstsqSolver self) {
  return f == Claims::kMixedToCSNE ? LstsqSolver::kCSNE : (f == Claims::kNoFallback ? self : LstsqSolver::kQR);
}

TEST_P(SolverClaims, FallbackRunsItsTarget) {
  const Problem pr = FallbackTrigger(claims().fallback);
  EXPECT_EQ(SolveCopy(pr.Phi, pr.y, solver()).result.used, FallbackTarget(claims().fallback, solver()));
}

TEST_P(SolverClaims, FallbackRecordsItsReason) {
  const Problem pr = FallbackTrigger(claims().fallback);
  const Solved s = SolveCopy(pr.Phi, pr.y, solver());
  switch (claims().fallback) {
    case Claims::kAutoToQR:
      EXPECT_STREQ(s.diagnostics.fallback, "cond_estimate above auto_cond_limit");
      break;
    case Claims::kMixedToCSNE:
      EXPECT_STRNE(s.diagnostics.mixed_fallback, "");
      EXPECT_STREQ(s.diagnostics.fallback, "");
      break;
    case Claims::kWideToQR:
      EXPECT_STREQ(s.diagnostics.fallback, "T < p: the Gram matrix is singular");
      break;
    case Claims::kNoFallback:
      EXPECT_STREQ(s.diagnostics.fallback, "");
      EXPECT_STREQ(s.diagnostics.mixed_fallback, "");
      break;
  }
}

// After a fallback the result is the target solver's, bit for bit (rank, estimate, θ).
TEST_P(SolverClaims, FallbackGivesTheTargetsResultBitForBit) {
  if (claims().fallback == Claims::kNoFallback) GTEST_SKIP() << "has no fallback";
  const Problem pr = FallbackTrigger(claims().fallback);
  const Solved s = SolveCopy(pr.Phi, pr.y, solver());
  const Solved target = SolveCopy(pr.Phi, pr.y, FallbackTarget(claims().fallback, solver()));
  EXPECT_EQ(s.result.rank, target.result.rank);
  EXPECT_EQ(s.result.full_rank, target.result.full_rank);
  EXPECT_EQ(std::memcmp(&s.result.cond_estimate, &target.result.cond_estimate, sizeof(double)), 0);
  if (target.result.full_rank) {
    EXPECT_TRUE(SameBits(s.result.theta, target.result.theta));
  }
}

INSTANTIATE_TEST_SUITE_P(EverySolver, SolverClaims, ::testing::ValuesIn(LstsqSolverTable()), SolverName);

// ---- The learner -----------------------------------------------------------------------------

class LearnerClaims : public ::testing::TestWithParam<LstsqSolverInfo> {};

// Exploration σ² = 0 with T ≥ p: the inputs are a linear function of the state, Φ is rank
// deficient, and the run stops at its first regression with `rank_deficient`.
TEST_P(LearnerClaims, ZeroExplorationEndsRankDeficient) {
  Config c;
  c.Set("sigma2", 0.0);
  c.Set("solver", GetParam().name);
  const LearnReport rep = RunLearn(Resolve(c));
  EXPECT_EQ(rep.learn.status, LearnStatus::kRankDeficient);
  EXPECT_EQ(rep.learn.iterations, 1);
}

// One row short of the p unknowns (T = p − 1, allowed only by the threshold studies):
// `rank_deficient` at the first regression.
TEST_P(LearnerClaims, OneRowShortEndsRankDeficient) {
  Config c;
  c.Set("solver", GetParam().name);
  const int p = Resolve(c).feature_count();
  c.Set("T", p - 1);
  const LearnReport rep = RunLearn(Resolve(c, {/*allow_underdetermined=*/true}));
  EXPECT_EQ(rep.learn.status, LearnStatus::kRankDeficient);
  EXPECT_EQ(rep.learn.iterations, 1);
}

INSTANTIATE_TEST_SUITE_P(EverySolver, LearnerClaims, ::testing::ValuesIn(LstsqSolverTable()), SolverName);

// The claims table above lists every solver of the registry once.
TEST(SolverClaimsTable, ListsEverySolver) {
  for (const LstsqSolverInfo& info : LstsqSolverTable()) EXPECT_NO_THROW(ClaimsOf(info.solver)) << info.name;
  EXPECT_EQ(std::size(kClaims), LstsqSolverTable().size());
}

}  // namespace
}  // namespace epinet
