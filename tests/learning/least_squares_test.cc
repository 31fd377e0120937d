// The least-squares solvers of the Bellman regression (docs/method.md §2, "Solving it"):
// `qr` bit for bit the original solver, every solver against an extended-precision oracle on well
// and badly scaled Φ, the fallback of `auto`, the rank check (σ² = 0), thread-count invariance,
// and the accuracy of `auto` against the known-model H_W on the paper's plants.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <ostream>
#include <random>
#include <string>

#include <unistd.h>

#include "epinet/jobs/learn_job.h"
#include "epinet/known_model/lqr.h"
#include "epinet/learning/least_squares.h"
#include "learning/least_squares_oracle.h"
#include "epinet/learning/policy_iteration.h"
#include "epinet/learning/quadratic_features.h"
#include "epinet/plants/problem.h"
#include "epinet/plants/resolve.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"
#include "support/settings.h"

// Counting malloc for the workspace test: forwards to glibc and records, while enabled, the
// largest request. Sanitizers bring their own allocator: the test is skipped there.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define EPINET_COUNT_MALLOC 0
#else
#define EPINET_COUNT_MALLOC 1
#endif
namespace {
std::atomic<bool> g_count_malloc{false};
std::atomic<size_t> g_largest_malloc{0};
}  // namespace
#if EPINET_COUNT_MALLOC
extern "C" void* __libc_malloc(size_t size);
extern "C" void* malloc(size_t size) {
  if (g_count_malloc.load(std::memory_order_relaxed)) {
    size_t prev = g_largest_malloc.load(std::memory_order_relaxed);
    while (size > prev && !g_largest_malloc.compare_exchange_weak(prev, size)) {
    }
  }
  return __libc_malloc(size);
}
#endif

namespace epinet {

// Parameterised tests print a solver table row by its name.
void PrintTo(const LstsqSolverInfo& info, std::ostream* os) { *os << info.name; }

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using testing::Resolved;

// The learner's original solver, verbatim: `qr`, `colpiv_qr` and `normal` must reproduce it.
LstsqResult OriginalSolve(MatrixXd& Phi, const VectorXd& y, LstsqSolver solver) {
  const Eigen::Index T = Phi.rows(), p = Phi.cols();
  const double eps = std::numeric_limits<double>::epsilon();
  LstsqResult out;
  VectorXd scale = Phi.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < p; ++j) {
    if (!(scale(j) > 0.0) || !std::isfinite(scale(j))) scale(j) = 1.0;
    Phi.col(j) /= scale(j);
  }
  auto finish_from_diag = [&](const VectorXd& d) {
    const double dmax = d.size() ? d.maxCoeff() : 0.0;
    const double thresh = dmax * static_cast<double>(std::max(T, p)) * eps;
    out.rank = static_cast<int>((d.array() > thresh).count());
    out.cond_estimate = (d.size() && d.minCoeff() > 0.0) ? dmax / d.minCoeff()
                                                         : std::numeric_limits<double>::infinity();
    out.full_rank = (T >= p) && out.rank == p;
  };
  switch (solver) {
    case LstsqSolver::kColPivQR: {
      Eigen::ColPivHouseholderQR<Eigen::Ref<MatrixXd>> qr(Phi);
      finish_from_diag(qr.matrixQR().diagonal().cwiseAbs());
      if (out.full_rank) out.theta = qr.solve(y);
      break;
    }
    case LstsqSolver::kNormal: {
      MatrixXd G = MatrixXd::Zero(p, p);
      G.selfadjointView<Eigen::Lower>().rankUpdate(Phi.transpose());
      Eigen::LDLT<MatrixXd> ldlt(G.selfadjointView<Eigen::Lower>());
      finish_from_diag(ldlt.vectorD().cwiseAbs().cwiseSqrt());
      if (out.full_rank) out.theta = ldlt.solve(Phi.transpose() * y);
      break;
    }
    default: {
      Eigen::HouseholderQR<Eigen::Ref<MatrixXd>> qr(Phi);
      finish_from_diag(qr.matrixQR().diagonal().cwiseAbs());
      if (out.full_rank) out.theta = qr.solve(y);
      break;
    }
  }
  if (out.full_rank) out.theta.array() /= scale.array();
  return out;
}

bool SameBits(const VectorXd& a, const VectorXd& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}
double RelErr(const VectorXd& a, const VectorXd& b) { return (a - b).norm() / b.norm(); }

// One episode of the learner's first iteration on a paper plant (point mass from W = 0,
// cart-pole from its nominal W0), with the known-model Q-function H_W of that policy: the
// regression is consistent, so ‖H(θ) − H_W‖/‖H_W‖ is pure numerical error.
struct Regression {
  MatrixXd Phi;
  VectorXd y;
  MatrixXd H_W;
  int N = 0;
};
// half_optimal: the episode under W = W*/2 instead of W0 (the benchmark's regression, better
// conditioned than the learner's first one from W0 = 0).
Regression MakeRegression(std::string plant, int n, double sigma2 = 0.01, int T = 0, std::uint64_t seed = 1,
                          bool half_optimal = false) {
  Config c;
  c.Set("plant", plant);
  c.Set("n", n);
  c.Set("seed", seed);
  c.Set("sigma2", sigma2);
  const int p = FeatureCount(4 + 2 * n);
  c.Set("T", T > 0 ? T : (n == 10 ? (plant == "pointmass" ? 500 : 400) : 2 * p));
  const Settings s = Resolve(c);
  Rng rng(s.seed);
  const Problem pr = BuildProblem(s, rng);
  auto lin = MakeLinearPlant(pr);
  const AugmentedSystem sys = pr.PaperSystem();
  PolicyIterationSettings ps;
  ps.T = s.T;
  ps.sigma2 = s.sigma2;
  ps.gamma = s.gamma;
  const Eigen::MatrixXd W =
      half_optimal ? Eigen::MatrixXd(0.5 * DiscountedDare(sys.A, sys.B, pr.cost.Q, pr.cost.R, s.gamma).W) : pr.W0;
  EpisodeData data;
  CollectEpisode(*lin, pr.cost, pr.D, W, ps, rng, data);
  EXPECT_EQ(data.status, LearnStatus::kConverged);
  Regression r;
  r.Phi = data.Phi;
  r.y = data.y;
  r.N = s.state_dim() + n;
  r.H_W = QFunction(sys.A, sys.B, pr.cost.Q, pr.cost.R,
                    PolicyValue(sys.A, sys.B, pr.cost.Q, pr.cost.R, W, s.gamma), s.gamma);
  return r;
}
double HEvalErr(const VectorXd& theta, const Regression& r) {
  return (UnpackSymmetric(theta, r.N) - r.H_W).norm() / r.H_W.norm();
}

const Regression& PointMass10() {
  static const Regression r = MakeRegression("pointmass", 10);
  return r;
}
const Regression& CartPole10() {
  static const Regression r = MakeRegression("cartpole", 10);
  return r;
}
const Regression& PointMass20() {
  static const Regression r = MakeRegression("pointmass", 20);
  return r;
}
const Regression& PointMass20Half() {
  static const Regression r = MakeRegression("pointmass", 20, 0.01, 0, 1, /*half_optimal=*/true);
  return r;
}

// T × p, singular values κ^{-i/(p−1)} (so κ(A) ≈ κ after equilibration), columns scaled by
// S = diag(10^{±scale_decades/2}) (the raw Φ is then far worse conditioned), y = Φθ* + noise.
// Φ S⁻¹ with the same y has the solution S θ: `unscaled` is that Φ S⁻¹.
struct Synthetic {
  MatrixXd Phi, unscaled;
  VectorXd y, S;
};
Synthetic MakeSynthetic(int T, int p, double kappa, double scale_decades, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N01;
  auto gaussian = [&](int r, int c) {
    MatrixXd M(r, c);
    for (int j = 0; j < c; ++j)
      for (int i = 0; i < r; ++i) M(i, j) = N01(rng);
    return M;
  };
  const MatrixXd U = gaussian(T, p).householderQr().householderQ() * MatrixXd::Identity(T, p);
  const MatrixXd V = gaussian(p, p).householderQr().householderQ() * MatrixXd::Identity(p, p);
  VectorXd sigma(p);
  for (int i = 0; i < p; ++i) sigma(i) = std::pow(kappa, -static_cast<double>(i) / (p - 1));
  Synthetic s;
  s.unscaled = U * sigma.asDiagonal() * V.transpose();
  s.y = s.unscaled * gaussian(p, 1) + 1e-3 * gaussian(T, 1);
  // Shuffle the decades over the columns so that no column order hides the scaling.
  s.S.resize(p);
  for (int j = 0; j < p; ++j) s.S(j) = std::pow(10.0, scale_decades * (((j * 37) % p) / (p - 1.0) - 0.5));
  s.Phi = s.unscaled * s.S.asDiagonal();
  return s;
}

// The extended-precision oracle (least_squares_oracle.h).
VectorXd Oracle(const MatrixXd& Phi, const VectorXd& y) { return testing::LongDoubleLeastSquares(Phi, y); }
const LstsqSolver kAll[] = {LstsqSolver::kAuto,    LstsqSolver::kQR,     LstsqSolver::kColPivQR,
                            LstsqSolver::kCSNE,    LstsqSolver::kCholQR2, LstsqSolver::kNormal,
                            LstsqSolver::kMixed};

// CollectEpisode assembles Φ column by column; it is bit for bit the matrix of the rows
// BellmanFeatures(z_t, z'_t) (docs/method.md §2).
TEST(LstsqData, EpisodeMatrixEqualsItsRowFeatures) {
  for (std::string plant : {"pointmass", "cartpole"}) {
    Config c;
    c.Set("plant", plant);
    const Settings s = Resolve(c);
    Rng rng(s.seed);
    const Problem pr = BuildProblem(s, rng);
    auto lin = MakeLinearPlant(pr);
    PolicyIterationSettings ps;
    ps.T = s.T;
    EpisodeData data;
    CollectEpisode(*lin, pr.cost, pr.D, pr.W0, ps, rng, data);
    ASSERT_EQ(data.steps, s.T);
    VectorXd row(data.Phi.cols());
    bool same = true;
    for (int t = 0; t < s.T; ++t) {
      BellmanFeatures(data.Z.row(t).transpose(), data.Z_next.row(t).transpose(), ps.gamma, row);
      const VectorXd phi_t = data.Phi.row(t).transpose();
      same = same && SameBits(phi_t, row);
    }
    EXPECT_TRUE(same) << plant;
    // z'_t's state part is the next z's state part.
    EXPECT_TRUE(data.Z_next.topLeftCorner(s.T - 1, s.state_dim()) == data.Z.block(1, 0, s.T - 1, s.state_dim()));
  }
}

// The solver table: every row's name parses back to its solver and prints as itself.
class LstsqNames : public ::testing::TestWithParam<LstsqSolverInfo> {};

TEST_P(LstsqNames, NameRoundTrips) {
  EXPECT_EQ(ParseLstsqSolver(GetParam().name), GetParam().solver);
  EXPECT_STREQ(ToString(GetParam().solver), GetParam().name);
}

TEST_P(LstsqNames, HasADescription) { EXPECT_GT(std::strlen(GetParam().description), 10u); }

TEST_P(LstsqNames, IsListedInTheNames) {
  const std::string names = ", " + LstsqSolverNames() + ",";
  EXPECT_NE(names.find(std::string(", ") + GetParam().name + ","), std::string::npos) << names;
}

INSTANTIATE_TEST_SUITE_P(EverySolver, LstsqNames, ::testing::ValuesIn(LstsqSolverTable()),
                         [](const ::testing::TestParamInfo<LstsqSolverInfo>& i) { return std::string(i.param.name); });

TEST(LstsqNamesTable, OneRowPerSolverInEnumOrder) {
  ASSERT_EQ(LstsqSolverTable().size(), std::size(kAll));
  for (size_t i = 0; i < std::size(kAll); ++i) EXPECT_EQ(LstsqSolverTable()[i].solver, kAll[i]) << i;
}

TEST(LstsqNamesTable, NamesJoinWithTheSeparator) {
  EXPECT_EQ(LstsqSolverNames(), "auto, qr, colpiv_qr, csne, cholqr2, normal, mixed");
  EXPECT_EQ(LstsqSolverNames(" | "), "auto | qr | colpiv_qr | csne | cholqr2 | normal | mixed");
}

TEST(LstsqNamesTable, UnknownNameIsAOneLineErrorListingEveryName) {
  try {
    ParseLstsqSolver("svd");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("\"svd\""), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos);
    EXPECT_NE(what.find(LstsqSolverNames()), std::string::npos) << what;
  }
}

TEST(LstsqNamesTable, AutoIsTheLearnersDefault) { EXPECT_EQ(PolicyIterationSettings{}.solver, LstsqSolver::kAuto); }

// `qr`, `colpiv_qr` and `normal` reproduce the original solver bit for bit (fresh object, reused
// object, convenience function), on the learner's regressions, rank-deficient and wide ones.
TEST(LstsqBitIdentity, ReferenceSolversMatchTheOriginal) {
  const Regression& pm = PointMass10();
  const Regression zero = MakeRegression("pointmass", 10, /*sigma2=*/0.0);
  const MatrixXd wide = pm.Phi.topRows(250);
  const VectorXd wide_y = pm.y.head(250);
  struct Case {
    const MatrixXd* Phi;
    const VectorXd* y;
  };
  for (const Case& c : {Case{&pm.Phi, &pm.y}, Case{&CartPole10().Phi, &CartPole10().y},
                        Case{&zero.Phi, &zero.y}, Case{&wide, &wide_y}})
    for (LstsqSolver solver : {LstsqSolver::kQR, LstsqSolver::kColPivQR, LstsqSolver::kNormal}) {
      MatrixXd a = *c.Phi;
      const LstsqResult ref = OriginalSolve(a, *c.y, solver);
      LeastSquares ls;
      for (int round = 0; round < 2; ++round) {
        MatrixXd b = *c.Phi;
        const LstsqResult& got = ls.Solve(b, *c.y, solver);
        EXPECT_EQ(got.used, solver);
        EXPECT_EQ(got.rank, ref.rank) << ToString(solver);
        EXPECT_EQ(got.full_rank, ref.full_rank);
        EXPECT_EQ(std::memcmp(&got.cond_estimate, &ref.cond_estimate, sizeof(double)), 0);
        if (ref.full_rank) {
          EXPECT_TRUE(SameBits(got.theta, ref.theta)) << ToString(solver);
        } else {
          EXPECT_TRUE(got.theta.array().isNaN().all());
        }
        EXPECT_TRUE(b == a) << "Φ is left as the original solver leaves it";
      }
      MatrixXd d = *c.Phi;
      const LstsqResult one = SolveLeastSquares(d, *c.y, solver);
      EXPECT_EQ(one.theta.size(), ref.theta.size());
      if (ref.full_rank) {
        EXPECT_TRUE(SameBits(one.theta, ref.theta));
      }
    }
}

// Every solver against the extended-precision oracle, on a well scaled Φ and on the same Φ with
// its columns scaled over 12 decades (Φ S, solution S⁻¹θ): equilibration makes the scaling
// irrelevant, so the rank, the condition estimate and S θ̂ agree with the well-scaled problem.
// Bounds: c·u·κ(A)… for the backward-stable methods (κ = 1e3: 1e-11), c·u·κ² for the normal
// equations.
TEST(LstsqAccuracy, EverySolverAgainstTheOracleWellAndBadlyScaled) {
  const int T = 400, p = 120;
  const Synthetic bad = MakeSynthetic(T, p, 1e3, 12.0, 7);  // column norms over 12 decades
  struct {
    MatrixXd Phi;
    VectorXd y;
  } well{bad.unscaled, bad.y};
  const VectorXd x_well = Oracle(well.Phi, well.y);
  // Without equilibration the badly scaled Φ has diag(R) spread over > 1e10.
  {
    const Eigen::HouseholderQR<MatrixXd> raw(bad.Phi);
    const VectorXd d = raw.matrixQR().diagonal().cwiseAbs();
    ASSERT_GT(d.maxCoeff() / d.minCoeff(), 1e10);
  }
  for (LstsqSolver solver : kAll) {
    LeastSquares ls;
    MatrixXd a = well.Phi;
    const LstsqResult rw = ls.Solve(a, well.y, solver);
    MatrixXd b = bad.Phi;
    const LstsqResult rb = ls.Solve(b, bad.y, solver);
    const double tol = solver == LstsqSolver::kNormal ? 1e-8 : 1e-11;
    SCOPED_TRACE(ToString(solver));
    EXPECT_EQ(rw.rank, p);
    EXPECT_EQ(rb.rank, p);
    EXPECT_TRUE(rw.full_rank && rb.full_rank);
    EXPECT_LT(RelErr(rw.theta, x_well), tol);
    EXPECT_LT(RelErr(VectorXd(bad.S.cwiseProduct(rb.theta)), x_well), tol);
    // Equilibration: the estimate of the badly scaled Φ is within 10× of the well-scaled one.
    EXPECT_GT(rw.cond_estimate, 10.0);
    EXPECT_LT(rw.cond_estimate, 1e4);
    EXPECT_LT(rb.cond_estimate, 10 * rw.cond_estimate);
    EXPECT_GT(rb.cond_estimate, 0.1 * rw.cond_estimate);
    if (solver == LstsqSolver::kAuto) {  // p = 120 < mixed_min_unknowns
      EXPECT_EQ(rw.used, LstsqSolver::kCSNE);
      EXPECT_EQ(rb.used, LstsqSolver::kCSNE);
    }
    if (solver == LstsqSolver::kMixed) {
      EXPECT_EQ(rw.used, LstsqSolver::kMixed);
      EXPECT_EQ(rb.used, LstsqSolver::kMixed);
    }
  }
}

// The Cholesky factor's estimate equals QR's diagonal ratio (R is the same factor up to signs).
TEST(LstsqAccuracy, CholeskyConditionEstimateMatchesQR) {
  for (const Regression* r : {&PointMass10(), &CartPole10()}) {
    LeastSquares ls;
    MatrixXd a = r->Phi, b = r->Phi;
    const double qr = ls.Solve(a, r->y, LstsqSolver::kQR).cond_estimate;
    const double csne = ls.Solve(b, r->y, LstsqSolver::kCSNE).cond_estimate;
    EXPECT_NEAR(csne / qr, 1.0, 1e-5) << qr << " vs " << csne;
  }
}

// `auto` leaves the fast path on an ill-conditioned Φ and then is `qr` bit for bit; the
// Gram-matrix solvers alone would lose digits there. On κ = 1e3 it stays on the fast path.
TEST(LstsqFallback, IllConditionedPhiFallsBackToQR) {
  const int T = 300, p = 80;
  for (double kappa : {1e7, 1e9, 1e12}) {
    const Synthetic s = MakeSynthetic(T, p, kappa, 6.0, 3);
    LeastSquares ls;
    MatrixXd a = s.Phi, b = s.Phi;
    const LstsqResult au = ls.Solve(a, s.y, LstsqSolver::kAuto);
    const char* why = ls.diagnostics().fallback;
    const LstsqResult qr = ls.Solve(b, s.y, LstsqSolver::kQR);
    EXPECT_EQ(au.used, LstsqSolver::kQR) << "κ = " << kappa;
    EXPECT_STRNE(why, "") << "κ = " << kappa;
    EXPECT_EQ(au.rank, qr.rank);
    EXPECT_EQ(au.full_rank, qr.full_rank);
    if (qr.full_rank) {
      EXPECT_TRUE(SameBits(au.theta, qr.theta)) << "κ = " << kappa;
    }
  }
  const Synthetic ok = MakeSynthetic(T, p, 1e3, 6.0, 3);
  LeastSquares ls;
  MatrixXd a = ok.Phi;
  EXPECT_EQ(ls.Solve(a, ok.y, LstsqSolver::kAuto).used, LstsqSolver::kCSNE);
  EXPECT_STREQ(ls.diagnostics().fallback, "");
  EXPECT_GE(ls.diagnostics().corrections, 1);
  EXPECT_TRUE(a == ok.Phi) << "the semi-normal path only reads Φ";
}

// The mixed-precision path contracts by ≈ c u₃₂ κ² per correction: at κ = 1e4…1e5 it cannot
// converge (or its float factor breaks down), `auto` and `mixed` say so and continue on the
// double Gram matrix, whose result is as accurate as Householder QR. `auto` makes the attempt
// only after a regression that predicted a fast contraction (here κ = 30, which stays mixed
// and is as accurate as QR too); after the failure it predicts a slow one and does not try again.
TEST(LstsqFallback, MixedPrecisionLeavesForTheDoubleGramMatrix) {
  const int T = 400, p = 100;
  const Synthetic good = MakeSynthetic(T, p, 30.0, 6.0, 11);
  for (double kappa : {1e4, 1e5 / 2}) {
    const Synthetic s = MakeSynthetic(T, p, kappa, 6.0, 11);
    const VectorXd x = Oracle(s.Phi, s.y);
    for (LstsqSolver solver : {LstsqSolver::kAuto, LstsqSolver::kMixed}) {
      SCOPED_TRACE(std::string(ToString(solver)) + " κ = " + std::to_string(kappa));
      LstsqOptions o;
      o.mixed_min_unknowns = 0;  // auto may take the mixed path at any size
      LeastSquares ls(o);
      if (solver == LstsqSolver::kAuto) {
        MatrixXd g = good.Phi;
        ASSERT_EQ(ls.Solve(g, good.y, solver).used, LstsqSolver::kCSNE) << "a new workspace starts on csne";
        ASSERT_LE(ls.mixed_outlook(), kMixedOutlookLimit);
      }
      MatrixXd a = s.Phi, b = s.Phi;
      const LstsqResult res = ls.Solve(a, s.y, solver);
      const std::string why = ls.diagnostics().mixed_fallback;
      EXPECT_EQ(res.used, LstsqSolver::kCSNE);
      EXPECT_NE(why, "");
      EXPECT_STREQ(ls.diagnostics().fallback, "");
      EXPECT_TRUE(res.full_rank);
      EXPECT_EQ(res.rank, p);
      EXPECT_GT(ls.mixed_outlook(), kMixedOutlookLimit) << "the csne that took over predicts a slow contraction";
      if (solver == LstsqSolver::kAuto) {
        MatrixXd c = s.Phi;
        const LstsqResult again = ls.Solve(c, s.y, solver);
        EXPECT_EQ(again.used, LstsqSolver::kCSNE);
        EXPECT_STREQ(ls.diagnostics().mixed_fallback, "") << "no second attempt";
        EXPECT_TRUE(SameBits(again.theta, res.theta)) << "the same csne result";
      }
      const LstsqResult qr = ls.Solve(b, s.y, LstsqSolver::kQR);
      EXPECT_LT(RelErr(res.theta, x), std::max(10 * RelErr(qr.theta, x), 1e-13));
      EXPECT_TRUE(a == s.Phi) << "the Gram-matrix paths only read Φ";
    }
  }
  const VectorXd x = Oracle(good.Phi, good.y);
  LstsqOptions o;
  o.mixed_min_unknowns = 0;
  LeastSquares ls(o);
  MatrixXd a0 = good.Phi, a = good.Phi, b = good.Phi;
  EXPECT_TRUE(std::isinf(ls.mixed_outlook()));
  ls.Solve(a0, good.y, LstsqSolver::kAuto);
  const LstsqResult res = ls.Solve(a, good.y, LstsqSolver::kAuto);
  EXPECT_EQ(res.used, LstsqSolver::kMixed);
  EXPECT_STREQ(ls.diagnostics().mixed_fallback, "");
  EXPECT_GE(ls.diagnostics().corrections, 2);
  EXPECT_EQ(ls.mixed_outlook(), ls.diagnostics().first_correction) << "a mixed solve predicts from its own ε₁";
  const LstsqResult qr = ls.Solve(b, good.y, LstsqSolver::kQR);
  EXPECT_LT(RelErr(res.theta, x), std::max(10 * RelErr(qr.theta, x), 1e-14));
  ls.Reserve(T, p);
  EXPECT_TRUE(std::isinf(ls.mixed_outlook())) << "Reserve starts a new problem";
}

// The mixed outlook's premise: csne's first correction scaled by u₃₂/u₆₄ predicts the mixed
// refinement's own first correction (both ≈ c u κ²) to within a factor of 4 (measured: 1.03…1.7
// times it) on the benchmark's n = 20 regression and on synthetic ones of κ = 10…300.
TEST(LstsqFallback, TheMixedOutlookPredictsTheMixedContraction) {
  std::vector<std::pair<std::string, const Regression*>> learner = {{"n = 20, W = W*/2", &PointMass20Half()}};
  auto check = [](const std::string& what, const MatrixXd& Phi, const VectorXd& y) {
    SCOPED_TRACE(what);
    LstsqOptions o;
    o.mixed_min_unknowns = 0;
    LeastSquares csne(o), mixed(o);
    MatrixXd a = Phi, b = Phi;
    ASSERT_EQ(csne.Solve(a, y, LstsqSolver::kCSNE).used, LstsqSolver::kCSNE);
    const double predicted = csne.mixed_outlook();
    EXPECT_EQ(predicted, kMixedOverDoubleRounding * csne.diagnostics().first_correction);
    ASSERT_EQ(mixed.Solve(b, y, LstsqSolver::kMixed).used, LstsqSolver::kMixed) << mixed.diagnostics().mixed_fallback;
    const double measured = mixed.diagnostics().first_correction;
    EXPECT_GT(predicted, measured / 4) << "measured " << measured;
    EXPECT_LT(predicted, measured * 4) << "measured " << measured;
  };
  for (const auto& [what, r] : learner) check(what, r->Phi, r->y);
  for (double kappa : {10.0, 100.0, 300.0}) {
    const Synthetic s = MakeSynthetic(2000, 200, kappa, 6.0, 5);
    check("synthetic κ = " + std::to_string(kappa), s.Phi, s.y);
  }
}

// Exploration σ² = 0 with T ≥ p: the inputs are a linear function of the state, Φ is rank
// deficient, every solver says so and the learner stops with `rank_deficient`.
TEST(LstsqRank, ZeroExplorationIsRankDeficient) {
  for (std::string plant : {"pointmass", "cartpole"}) {
    const Regression r = MakeRegression(plant, 10, /*sigma2=*/0.0);
    ASSERT_GE(r.Phi.rows(), r.Phi.cols());
    for (LstsqSolver solver : kAll) {
      LeastSquares ls;
      MatrixXd a = r.Phi;
      const LstsqResult& res = ls.Solve(a, r.y, solver);
      EXPECT_FALSE(res.full_rank) << plant << " " << ToString(solver);
      EXPECT_LT(res.rank, r.Phi.cols()) << plant << " " << ToString(solver);
      EXPECT_TRUE(res.theta.array().isNaN().all());
    }
    Config c;
    c.Set("plant", plant);
    c.Set("sigma2", 0.0);
    const LearnReport rep = RunLearn(Resolved(c));
    EXPECT_EQ(rep.learn.status, LearnStatus::kRankDeficient) << plant;
    ASSERT_EQ(rep.learn.history.size(), 1u);
    EXPECT_EQ(rep.learn.history[0].solver_used, LstsqSolver::kQR);  // auto fell back
    EXPECT_LT(rep.learn.history[0].rank, r.Phi.cols());
  }
}

TEST(LstsqRank, NonFiniteDataIsNotFullRank) {
  MatrixXd Phi = PointMass10().Phi;
  Phi(3, 5) = std::numeric_limits<double>::quiet_NaN();
  for (LstsqSolver solver : {LstsqSolver::kAuto, LstsqSolver::kCSNE, LstsqSolver::kCholQR2}) {
    LeastSquares ls;
    MatrixXd a = Phi;
    EXPECT_FALSE(ls.Solve(a, PointMass10().y, solver).full_rank) << ToString(solver);
  }
}

// θ is bit-identical for 1, 2 and 3 threads (n = 20: p = 990 runs the parallel Cholesky), and a
// whole learner run gives the same bits under ScopedLstsqThreads(1) and (2).
TEST(LstsqThreads, ResultDoesNotDependOnTheThreadCount) {
  const Regression& r = PointMass20();
  for (LstsqSolver solver : {LstsqSolver::kAuto, LstsqSolver::kCSNE, LstsqSolver::kCholQR2, LstsqSolver::kMixed}) {
    VectorXd first;
    for (int threads : {1, 2, 3}) {
      LstsqOptions o;
      o.threads = threads;
      LeastSquares ls(o);
      EXPECT_EQ(ls.threads(), threads);
      MatrixXd a = r.Phi;
      const LstsqResult& res = ls.Solve(a, r.y, solver);
      ASSERT_TRUE(res.full_rank);
      if (threads == 1) {
        first = res.theta;
      } else {
        EXPECT_TRUE(SameBits(res.theta, first)) << ToString(solver) << " threads " << threads;
      }
    }
  }
  for (std::string plant : {"pointmass", "cartpole"}) {
    Config c;
    c.Set("plant", plant);
    LearnReport one, two;
    {
      const ScopedLstsqThreads t(1);
      one = RunLearn(Resolved(c));
    }
    {
      const ScopedLstsqThreads t(2);
      two = RunLearn(Resolved(c));
    }
    ASSERT_EQ(one.learn.history.size(), two.learn.history.size());
    for (size_t k = 0; k < one.learn.history.size(); ++k) {
      const MatrixXd& a = one.learn.history[k].H;
      const MatrixXd& b = two.learn.history[k].H;
      ASSERT_EQ(a.size(), b.size());
      EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * a.size()), 0) << plant << " k " << k;
    }
  }
}

// On the paper's regressions `auto` takes the fast path, agrees with `qr` to ~1e-12 and is as
// close to the known H_W (≤ 1e-11 at n = 10, ≤ 1e-10 at n = 20).
TEST(LstsqAccuracy, AutoMatchesQROnPaperProblems) {
  struct Case {
    const Regression* r;
    double h_tol;
  };
  for (const Case& c : {Case{&PointMass10(), 1e-11}, Case{&CartPole10(), 1e-11}, Case{&PointMass20(), 1e-10}}) {
    LeastSquares ls;
    MatrixXd a = c.r->Phi, b = c.r->Phi;
    const VectorXd qr = ls.Solve(a, c.r->y, LstsqSolver::kQR).theta;
    const LstsqResult& au = ls.Solve(b, c.r->y, LstsqSolver::kAuto);
    // p = 300 stays on the double Gram matrix (LstsqOptions::mixed_min_unknowns); at p = 990
    // a new workspace starts on it too, and the first regression from W0 = 0 (too
    // ill-conditioned for the float factor) predicts that a mixed attempt would fail: the next
    // solve stays on csne without trying (next test: the mixed path taken where it pays).
    EXPECT_EQ(au.used, LstsqSolver::kCSNE);
    EXPECT_STREQ(ls.diagnostics().mixed_fallback, "");
    if (c.r->Phi.cols() >= 512) {
      EXPECT_GT(ls.mixed_outlook(), kMixedOutlookLimit);
      MatrixXd again = c.r->Phi;
      EXPECT_EQ(ls.Solve(again, c.r->y, LstsqSolver::kAuto).used, LstsqSolver::kCSNE);
      EXPECT_STREQ(ls.diagnostics().mixed_fallback, "");
    }
    EXPECT_LT(RelErr(au.theta, qr), 2e-12);  // measured 1e-13…8e-13
    EXPECT_LT(HEvalErr(au.theta, *c.r), c.h_tol);
    EXPECT_LT(HEvalErr(qr, *c.r), c.h_tol);
  }
}

// The benchmark's n = 20 regression (W = W*/2): after a first csne solve predicts a fast
// contraction, `auto` takes and keeps the mixed-precision result, which
// is as close to the oracle and to H_W as Householder QR's, bit-identical for 1, 2 and 3 threads.
TEST(LstsqAccuracy, MixedPrecisionOnTheBenchmarkRegression) {
  const Regression& r = PointMass20Half();
  const VectorXd x = Oracle(r.Phi, r.y);
  MatrixXd b = r.Phi;
  const VectorXd qr = LeastSquares().Solve(b, r.y, LstsqSolver::kQR).theta;
  VectorXd first;
  for (int threads : {1, 2, 3}) {
    LstsqOptions o;
    o.threads = threads;
    LeastSquares ls(o);
    MatrixXd a0 = r.Phi, a = r.Phi;
    ASSERT_EQ(ls.Solve(a0, r.y, LstsqSolver::kAuto).used, LstsqSolver::kCSNE) << "a new workspace starts on csne";
    ASSERT_LE(ls.mixed_outlook(), kMixedOutlookLimit);
    const LstsqResult& au = ls.Solve(a, r.y, LstsqSolver::kAuto);
    ASSERT_EQ(au.used, LstsqSolver::kMixed) << ls.diagnostics().mixed_fallback;
    EXPECT_TRUE(au.full_rank);
    EXPECT_EQ(au.rank, r.Phi.cols());
    EXPECT_GE(ls.diagnostics().corrections, 2);
    EXPECT_LE(ls.diagnostics().correction, 1e-12);
    EXPECT_TRUE(a == r.Phi) << "the mixed path only reads Φ";
    EXPECT_LT(RelErr(au.theta, x), std::max(2 * RelErr(qr, x), 1e-14));
    EXPECT_LT(HEvalErr(au.theta, r), std::max(2 * HEvalErr(qr, r), 1e-13));
    if (threads == 1) {
      first = au.theta;
    } else {
      EXPECT_TRUE(SameBits(au.theta, first)) << "threads " << threads;
    }
  }
}

// Whole runs at the paper's settings: every iteration's H within 1e-11 of the known H_{W_k}, the
// fast path taken and recorded, the same outcome as `qr`.
TEST(LstsqAccuracy, PaperSettingsLearnOnBothPlants) {
  for (std::string plant : {"pointmass", "cartpole"}) {
    Config c;
    c.Set("plant", plant);
    const LearnReport au = RunLearn(Resolved(c));
    c.Set("solver", ToString(LstsqSolver::kQR));
    const LearnReport qr = RunLearn(Resolved(c));
    EXPECT_EQ(au.learn.status, LearnStatus::kConverged);
    EXPECT_EQ(au.learn.iterations, qr.learn.iterations);
    for (const IterationMetrics& m : au.metrics) EXPECT_LT(m.H_eval_err, 1e-11) << plant;
    for (const IterationRecord& r : au.learn.history) EXPECT_EQ(r.solver_used, LstsqSolver::kCSNE);
    for (const IterationRecord& r : qr.learn.history) EXPECT_EQ(r.solver_used, LstsqSolver::kQR);
    EXPECT_LT((au.learn.W - qr.learn.W).norm() / qr.learn.W.norm(), 1e-11);
    // iterations.csv ends each row with the solver used, after its condition estimate.
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("epinet_lstsq_test_" + std::to_string(::getpid()));
    WriteLearnOutputs(dir.string(), au);
    std::ifstream csv(dir / "iterations.csv");
    std::string header, row;
    std::getline(csv, header);
    std::getline(csv, row);
    EXPECT_EQ(header.substr(header.size() - std::string(",cond_estimate,seconds,solver").size()),
              ",cond_estimate,seconds,solver");
    EXPECT_EQ(row.substr(row.rfind(',')), ",csne");
    std::filesystem::remove_all(dir);
  }
}

// After Reserve no solve allocates a p × p or T × p matrix (n = 20: p² doubles = 7.8 MB), and
// the fast solvers (auto, csne, mixed, cholqr2) allocate nothing of size at all: the packing
// buffers of their product kernels belong to the workspace (memory fresh from the system costs a
// page fault per 4 KiB on first touch). Without Reserve their first solve sizes the workspace and
// the second allocates nothing.
TEST(LstsqWorkspace, NoLargeAllocationAfterTheFirstSolve) {
#if !EPINET_COUNT_MALLOC
  GTEST_SKIP() << "sanitizer allocator";
#else
  const Regression& r = PointMass20();
  const size_t p = static_cast<size_t>(r.Phi.cols());
  constexpr size_t kSmall = 16 * 1024;  // bookkeeping, never a matrix or a packing buffer
  for (LstsqSolver solver : {LstsqSolver::kAuto, LstsqSolver::kCSNE, LstsqSolver::kMixed,
                             LstsqSolver::kCholQR2, LstsqSolver::kNormal, LstsqSolver::kQR,
                             LstsqSolver::kColPivQR}) {
    const bool fast = solver == LstsqSolver::kAuto || solver == LstsqSolver::kCSNE ||
                      solver == LstsqSolver::kMixed || solver == LstsqSolver::kCholQR2;
    for (bool reserve : {true, false}) {
      LstsqOptions o;
      o.threads = 2;
      LeastSquares ls(o);
      if (reserve) ls.Reserve(r.Phi.rows(), r.Phi.cols(), solver);
      MatrixXd a = r.Phi;
      g_largest_malloc = 0;
      g_count_malloc = true;
      ls.Solve(a, r.y, solver);
      g_count_malloc = false;
      const size_t first = g_largest_malloc.exchange(0);
      a = r.Phi;  // same size: no reallocation
      g_count_malloc = true;
      ls.Solve(a, r.y, solver);
      g_count_malloc = false;
      const size_t second = g_largest_malloc.load();
      const std::string what = std::string(ToString(solver)) + (reserve ? " after Reserve" : "");
      if (fast) {
        EXPECT_LT(second, kSmall) << what;
        if (reserve) {
          EXPECT_LT(first, kSmall) << what;
        } else {
          EXPECT_GE(first, p * p * sizeof(double)) << what << ": the first solve sizes it";
        }
      } else {
        // Eigen's blocked Householder and rank-update kernels take their own blocks (QR ≈ 1.5 MB
        // here, normal's rank update 5.3 MB).
        EXPECT_LT(second, p * p * sizeof(double)) << what;
        if (reserve) {
          EXPECT_LT(first, p * p * sizeof(double)) << what;
        }
      }
    }
  }
#endif
}

}  // namespace
}  // namespace epinet
