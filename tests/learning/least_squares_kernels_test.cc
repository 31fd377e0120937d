// The product kernels of the least-squares solvers that own their packing buffers, against the
// plain Eigen expressions they stand for: bit for bit, on shapes that take each of Eigen's paths
// (coefficient-based, matrix-vector, blocked with one and with several blocks along every
// dimension), in double and float, and with buffers that are reused rather than reallocated.
//
// The kernels are internal to least_squares.cc, so this test compiles that file itself (and does
// not link the learning library).
#include "epinet/learning/least_squares.cc"

#include <gtest/gtest.h>

#include <random>

namespace epinet {
namespace {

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

TEST(LstsqKernels, GramTilesAreBitIdenticalToEigensProduct) {
  CheckProductTransposed<MatrixXd>();
  CheckProductTransposed<MatrixXf>();
}

TEST(LstsqKernels, CholeskyUpdateIsBitIdenticalToEigensProduct) {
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

TEST(LstsqKernels, TriangularSolveIsBitIdenticalToEigensSolve) {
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
TEST(LstsqKernels, PackingBuffersAreReused) {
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
  // What Reserve sizes for a T × p problem covers every step of its Gram matrix (double and
  // float), CholeskyQR2's Q₁ and the Cholesky factorisation: those find the buffers large enough.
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
  EXPECT_EQ(CholeskyRecursive(Gp, 0, p, tiles, nullptr, &slot), -1);
  SolveRightLowerTransposed(Gp, Phi, nullptr, &slot);
  EXPECT_EQ(slot.a.data(), sa);
  EXPECT_EQ(slot.b.data(), sb);
  EXPECT_EQ(slot.a.size(), size_a);
  EXPECT_EQ(slot.b.size(), size_b);
}

}  // namespace
}  // namespace epinet
