// The kernels of the Gram-matrix solvers (learning/gram_kernels.h): the product kernels that own
// their packing buffers against the plain Eigen expressions they stand for, bit for bit, on shapes
// that take each of Eigen's paths (coefficient-based, matrix-vector, blocked with one and with
// several blocks along every dimension), in double and float; buffers that are reused rather
// than reallocated; the tile layout; and the team kernels against their definitions and
// bit-identical for any team size.
#include "epinet/learning/gram_kernels.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

namespace epinet::gram {
namespace {

using Eigen::MatrixXd;
using Eigen::MatrixXf;
using Eigen::VectorXd;
using Eigen::VectorXf;

template <class Mat>
Mat Random(Index rows, Index cols, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Mat m(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) m(i, j) = static_cast<typename Mat::Scalar>(normal(rng));
  return m;
}

template <class Mat>
bool Identical(const Mat& a, const Mat& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(typename Mat::Scalar) * a.size()) == 0;
}

struct Shape {
  Index rows, cols, depth;
};
// 3 + 4 + 5 < 20: coefficient-based; one row or column: matrix-vector; the rest blocked, the
// last ones with depth and width beyond one cache block (kc ≈ 256, mc ≈ 500 here).
const Shape kShapes[] = {{3, 4, 5},      {1, 40, 300},    {40, 1, 300},   {2, 2, 1980},
                         {96, 96, 1980}, {37, 300, 2500}, {512, 478, 1980}, {600, 700, 90}};

template <class Mat>
void CheckProductTransposed() {
  PackSpace pack;
  for (const Shape& s : kShapes) {
    const Mat X = Random<Mat>(s.depth, s.rows + s.cols + 3, 7);
    const Index a0 = 1, c0 = 2 + s.rows;  // two column blocks of X (offset: unaligned starts)
    Mat expected(s.rows, s.cols), got = Mat::Constant(s.rows, s.cols, 42);  // got: overwritten
    expected.noalias() = X.middleCols(a0, s.rows).transpose() * X.middleCols(c0, s.cols);
    ProductTransposedInto(X, a0, c0, got.block(0, 0, s.rows, s.cols), pack);
    EXPECT_TRUE(Identical(expected, got)) << s.rows << " x " << s.cols << " x " << s.depth;
  }
}

TEST(GramKernels, GramTilesAreBitIdenticalToEigensProductInDouble) { CheckProductTransposed<MatrixXd>(); }

TEST(GramKernels, GramTilesAreBitIdenticalToEigensProductInFloat) { CheckProductTransposed<MatrixXf>(); }

TEST(GramKernels, CholeskyUpdateIsBitIdenticalToEigensProduct) {
  PackSpace pack;
  for (const Shape& s : kShapes) {
    // L21 of the recursion: (rows + cols) × depth, both operands row blocks of it; D a block of G.
    const MatrixXd L = Random<MatrixXd>(s.rows + s.cols + 1, s.depth, 11);
    const MatrixXd G0 = Random<MatrixXd>(s.rows + 5, s.cols + 5, 13);
    MatrixXd expected = G0, got = G0;
    const auto A = L.middleRows(1, s.rows), B = L.middleRows(1 + s.rows, s.cols);
    expected.block(2, 3, s.rows, s.cols).noalias() -= A * B.transpose();
    SubtractProductTransposed(A, B, got.block(2, 3, s.rows, s.cols), pack);
    EXPECT_TRUE(Identical(expected, got)) << s.rows << " x " << s.cols << " x " << s.depth;
  }
}

TEST(GramKernels, TriangularSolveIsBitIdenticalToEigensSolve) {
  PackSpace pack;
  for (const Index n : {1, 5, 128, 496, 990})
    for (const Index rows : {1, 7, 300, 494}) {
      // A well-conditioned lower triangle (unit-sized diagonal) inside a larger matrix.
      MatrixXd G = Random<MatrixXd>(n + rows + 2, n + 2, 17);
      G.block(1, 1, n, n).diagonal().array() = 4.0 + G.block(1, 1, n, n).diagonal().array().abs();
      const auto L = G.block(1, 1, n, n);
      const MatrixXd X0 = Random<MatrixXd>(rows + 3, n + 1, 19);
      MatrixXd expected = X0, got = X0;
      auto Xe = expected.block(2, 1, rows, n);
      L.triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(Xe);
      SolveRightLowerTransposedBlock(L, got.block(2, 1, rows, n), pack);
      EXPECT_TRUE(Identical(expected, got)) << rows << " x " << n;
    }
}

// The buffers grow to the largest request and are then reused: no reallocation (and no fresh
// pages) for a repeated shape.
TEST(GramKernels, PackingBuffersAreReused) {
  PackSpace pack;
  const MatrixXd X = Random<MatrixXd>(1980, 1024, 23);
  MatrixXd G(512, 512);
  ProductTransposedInto(X, 0, 512, G.block(0, 0, 512, 512), pack);
  ASSERT_GT(pack.a.size(), 0);
  ASSERT_GT(pack.b.size(), 0);
  const double* a = pack.a.data();
  const double* b = pack.b.data();
  for (int k = 0; k < 2; ++k) {
    ProductTransposedInto(X, 0, 512, G.block(0, 0, 512, 512), pack);
    ProductTransposedInto(X, 5, 100, G.block(0, 0, 96, 96), pack);  // smaller: same buffers
  }
  EXPECT_EQ(pack.a.data(), a);
  EXPECT_EQ(pack.b.data(), b);
}

// What ReserveGramPacking sizes for a T × p problem covers every step of its Gram matrix
// (double and float), CholeskyQR2's Q₁ and the Cholesky factorisation: those find the buffers
// large enough.
TEST(GramKernels, ReservedPackingCoversEveryStep) {
  const Index T = 1980, p = 990;
  std::vector<PackSpace> slots(2);
  ReserveGramPacking(T, p, /*in_float=*/true, /*cholqr2=*/true, /*parallel_cholesky=*/true, slots);
  PackSpace& slot = slots[1];
  const double* sa = slot.a.data();
  const double* sb = slot.b.data();
  const Index size_a = slot.a.size(), size_b = slot.b.size();
  MatrixXd Phi = Random<MatrixXd>(T, p, 29), Gp(p, p);
  std::vector<Tile> tiles;
  GramLower(Phi, Gp, tiles, nullptr, &slot);
  const MatrixXf Pf = Phi.cast<float>();
  MatrixXf Gf(p, p);
  GramLower(Pf, Gf, tiles, nullptr, &slot);
  EXPECT_EQ(CholeskyLower(Gp, tiles, nullptr, &slot), -1);
  SolveRightLowerTransposed(Gp, Phi, nullptr, &slot);
  EXPECT_EQ(slot.a.data(), sa);
  EXPECT_EQ(slot.b.data(), sb);
  EXPECT_EQ(slot.a.size(), size_a);
  EXPECT_EQ(slot.b.size(), size_b);
}

// The tiles of a symmetric product cover its lower triangle (diagonal leaves as full squares)
// exactly once, and no tile exceeds the sizes of the decomposition.
TEST(GramKernels, TilesCoverTheLowerTriangleOnce) {
  for (const Index n : {1, 50, 96, 97, 300, 990, 1500}) {
    std::vector<Tile> tiles;
    AppendLowerTiles(0, n, tiles);
    Eigen::MatrixXi covered = Eigen::MatrixXi::Zero(n, n);
    for (const Tile& t : tiles) {
      covered.block(t.r0, t.c0, t.rows, t.cols).array() += 1;
      const bool diagonal = t.r0 == t.c0;
      EXPECT_LE(std::max(t.rows, t.cols), diagonal ? kDiagonalTile : kMaxRectTile) << n;
    }
    bool once = true;
    for (Index j = 0; j < n; ++j)
      for (Index i = j; i < n; ++i) once = once && covered(i, j) == 1;
    EXPECT_TRUE(once) << n;
  }
}

const MatrixXd& Phi500x300() {
  static const MatrixXd m = Random<MatrixXd>(500, 300, 31);
  return m;
}

// The lower triangle of GramLower's G is ΦᵀΦ (to rounding: the plain product blocks the depth
// differently).
TEST(GramKernels, GramLowerIsTheGramMatrix) {
  const MatrixXd& Phi = Phi500x300();
  MatrixXd G = MatrixXd::Zero(300, 300);
  std::vector<Tile> tiles;
  PackSpace pack;
  GramLower(Phi, G, tiles, nullptr, &pack);
  const MatrixXd expected = Phi.transpose() * Phi;
  const MatrixXd diff = (G - expected).triangularView<Eigen::Lower>();
  EXPECT_LT(diff.norm() / expected.norm(), 1e-14);
}

// CholeskyLower's L satisfies LLᵀ = G to rounding, also where the recursion splits (p > 128).
TEST(GramKernels, CholeskyLowerFactorsG) {
  const MatrixXd& Phi = Phi500x300();
  const MatrixXd G0 = Phi.transpose() * Phi;
  MatrixXd G = G0;
  std::vector<Tile> tiles;
  PackSpace pack;
  ASSERT_EQ(CholeskyLower(G, tiles, nullptr, &pack), -1);
  const MatrixXd L = G.triangularView<Eigen::Lower>();
  EXPECT_LT((L * L.transpose() - G0).norm() / G0.norm(), 1e-14);
}

// A singular G (a repeated column of Φ) is reported at the first pivot that is not positive.
TEST(GramKernels, CholeskyLowerReportsTheFirstNonPositivePivot) {
  MatrixXd Phi = Phi500x300();
  Phi.col(200) = Phi.col(3);
  MatrixXd G = Phi.transpose() * Phi;
  std::vector<Tile> tiles;
  PackSpace pack;
  const Index info = CholeskyLower(G, tiles, nullptr, &pack);
  EXPECT_GE(info, 199);  // a rounding-level positive pivot at 200 may pass and break a later one
  EXPECT_LT(info, 300);
}

TEST(GramKernels, CholeskySolveInPlaceSolvesLLt) {
  const MatrixXd& Phi = Phi500x300();
  const MatrixXd G0 = Phi.transpose() * Phi;
  MatrixXd L = G0;
  std::vector<Tile> tiles;
  PackSpace pack;
  ASSERT_EQ(CholeskyLower(L, tiles, nullptr, &pack), -1);
  const VectorXd b = Random<MatrixXd>(300, 1, 37);
  VectorXd x = b;
  CholeskySolveInPlace(L, x);
  EXPECT_LT((G0 * x - b).norm() / b.norm(), 1e-12);
}

// s = Φᵀ(y − Φv) in one pass, and r = y − Φv on the way.
TEST(GramKernels, FusedNormalResidualIsPhiTransposedResidual) {
  const MatrixXd& Phi = Phi500x300();
  const VectorXd v = Random<MatrixXd>(300, 1, 41), y = Random<MatrixXd>(500, 1, 43);
  VectorXd r(500), s(300);
  MatrixXd partial(300, FusedChunkCount(500));
  FusedNormalResidual(Phi, v, y, r, partial, s, nullptr);
  const VectorXd r_expected = y - Phi * v;
  const VectorXd s_expected = Phi.transpose() * r_expected;
  EXPECT_LT((r - r_expected).norm() / r_expected.norm(), 1e-14);
  EXPECT_LT((s - s_expected).norm() / s_expected.norm(), 1e-12);
}

// The mixed path's first pass: D = diag(‖φ_j‖) (1 for a zero column), A_f = fl₃₂(Φ D⁻¹) and
// D⁻¹Φᵀy.
TEST(GramKernels, EquilibrateToFloatScalesEveryColumnToUnitNorm) {
  MatrixXd Phi = Random<MatrixXd>(200, 20, 47);
  Phi.col(4) *= 1e6;
  Phi.col(7).setZero();
  const VectorXd y = Random<MatrixXd>(200, 1, 53);
  VectorXd inv_d(20), s(20);
  MatrixXf Af(200, 20);
  EquilibrateToFloat(Phi, y, inv_d, Af, s, nullptr);
  for (Index j = 0; j < 20; ++j) {
    const double d = Phi.col(j).norm();
    EXPECT_EQ(inv_d(j), j == 7 ? 1.0 : 1.0 / d) << j;
    if (j != 7) {
      EXPECT_NEAR(Af.col(j).cast<double>().norm(), 1.0, 1e-6) << j;
    }
    EXPECT_NEAR(s(j), Phi.col(j).dot(y) * inv_d(j), 1e-12 * (1.0 + std::abs(s(j)))) << j;
  }
}

// The Gram matrix, the Cholesky factorisation (p ≥ kParallelCholesky: its parallel steps) and
// X L⁻ᵀ give the same bits for 1, 2 and 3 threads.
TEST(GramKernels, TeamFactorisationIsBitIdenticalForAnyTeamSize) {
  const Index T = 700, p = 600;
  ASSERT_GE(p, kParallelCholesky);
  const MatrixXd Phi = Random<MatrixXd>(T, p, 59);
  MatrixXd G1, Q1;
  for (int threads : {1, 2, 3}) {
    ThreadTeam team(threads);
    std::vector<PackSpace> pack(3);
    std::vector<Tile> tiles;
    MatrixXd G(p, p);
    GramLower(Phi, G, tiles, &team, pack.data());
    ASSERT_EQ(CholeskyLower(G, tiles, &team, pack.data()), -1);
    MatrixXd Q = Phi;
    SolveRightLowerTransposed(G, Q, &team, pack.data());
    if (threads == 1) {
      G1 = G;
      Q1 = Q;
      continue;
    }
    EXPECT_TRUE(Identical(G, G1)) << "threads " << threads;
    EXPECT_TRUE(Identical(Q, Q1)) << "threads " << threads;
  }
}

// The passes over Φ (T·p ≥ kParallelPass: on the team) give the same bits for 1, 2 and 3
// threads.
TEST(GramKernels, TeamPassesAreBitIdenticalForAnyTeamSize) {
  const Index T = 16000, p = 500;
  ASSERT_GE(static_cast<double>(T) * static_cast<double>(p), kParallelPass);
  const MatrixXd Phi = Random<MatrixXd>(T, p, 61);
  const VectorXd v = Random<MatrixXd>(p, 1, 67), y = Random<MatrixXd>(T, 1, 71);
  VectorXd phit_y1, r1, s1;
  for (int threads : {1, 2, 3}) {
    ThreadTeam team(threads);
    VectorXd phit_y(p), r(T), s(p), r_fused(T);
    MultiplyTransposed(Phi, y, phit_y, &team);
    Residual(Phi, v, y, r, &team);
    MatrixXd partial(p, FusedChunkCount(T));
    FusedNormalResidual(Phi, v, y, r_fused, partial, s, &team);
    if (threads == 1) {
      phit_y1 = phit_y;
      r1 = r;
      s1 = s;
      continue;
    }
    EXPECT_TRUE(Identical(phit_y, phit_y1)) << "threads " << threads;
    EXPECT_TRUE(Identical(r, r1)) << "threads " << threads;
    EXPECT_TRUE(Identical(s, s1)) << "threads " << threads;
  }
}

}  // namespace
}  // namespace epinet::gram
