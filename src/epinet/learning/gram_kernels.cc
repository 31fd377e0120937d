#include "epinet/learning/gram_kernels.h"

#include <cmath>
#include <cstddef>

namespace epinet::gram {
namespace {

using Eigen::MatrixXd;
using Eigen::MatrixXf;
using Eigen::VectorXd;
using Eigen::VectorXf;
template <class S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;

// The off-diagonal rectangle rows × cols at (r0, c0) in blocks of at most kMaxRectTile.
void AppendRect(Index r0, Index c0, Index rows, Index cols, std::vector<Tile>& tiles) {
  const Index nr = (rows + kMaxRectTile - 1) / kMaxRectTile;
  const Index nc = (cols + kMaxRectTile - 1) / kMaxRectTile;
  for (Index i = 0; i < nr; ++i)
    for (Index j = 0; j < nc; ++j) {
      const Index rb = ChunkBegin(rows, nr, i), re = ChunkBegin(rows, nr, i + 1);
      const Index cb = ChunkBegin(cols, nc, j), ce = ChunkBegin(cols, nc, j + 1);
      tiles.push_back({r0 + rb, c0 + cb, re - rb, ce - cb});
    }
}

// Largest tiles first, for the dynamic schedule (the order does not affect the result).
void SortTiles(std::vector<Tile>& tiles) {
  std::sort(tiles.begin(), tiles.end(), [](const Tile& a, const Tile& b) {
    const Index ca = a.rows * a.cols, cb = b.rows * b.cols;
    if (ca != cb) return ca > cb;
    return a.r0 != b.r0 ? a.r0 < b.r0 : a.c0 < b.c0;
  });
}

// Eigen's blocking sizes (gemm_blocking_space) with buffers from a PackSpace. A product
// (kTrsm false) blocks all three dimensions with Eigen's default factor; a triangular solve on the
// right (kTrsm true) blocks depth and rows with factor 4 and keeps the full width.
template <class S, bool kTrsm>
class OwnedBlocking : public Eigen::internal::level3_blocking<S, S> {
 public:
  OwnedBlocking(Index rows, Index cols, Index depth) {
    this->m_mc = rows;
    this->m_nc = cols;
    this->m_kc = depth;
    if constexpr (kTrsm) {
      Index n = cols;
      Eigen::internal::computeProductBlockingSizes<S, S, 4>(this->m_kc, this->m_mc, n, Index{1});
    } else {
      Eigen::internal::computeProductBlockingSizes<S, S, 1>(this->m_kc, this->m_mc, this->m_nc, Index{1});
    }
    size_a_ = static_cast<std::size_t>(this->m_kc * std::min(rows, this->m_mc));
    size_b_ = static_cast<std::size_t>(this->m_kc * std::min(cols, this->m_nc));
  }
  // Bytes of the two buffers the kernel will use.
  std::size_t bytes_a() const { return size_a_ * sizeof(S); }
  std::size_t bytes_b() const { return size_b_ * sizeof(S); }
  void Attach(PackSpace& pack) {
    this->m_blockA = reinterpret_cast<S*>(Grow(pack.a, bytes_a()));
    this->m_blockB = reinterpret_cast<S*>(Grow(pack.b, bytes_b()));
  }

 private:
  // The buffer as raw, aligned storage of at least `bytes` (it only grows).
  static double* Grow(Eigen::VectorXd& buffer, std::size_t bytes) {
    const Index doubles = static_cast<Index>((bytes + sizeof(double) - 1) / sizeof(double));
    if (buffer.size() < doubles) buffer.setZero(doubles);
    return buffer.data();
  }
  std::size_t size_a_ = 0, size_b_ = 0;
};

// Whether Eigen evaluates a rows × cols product of depth `depth` with its blocked kernel (else
// with a coefficient-based or matrix-vector product, left to the plain expression).
bool BlockedProduct(Index rows, Index cols, Index depth) {
  return kOwnPacking && rows > 1 && cols > 1 && depth > 0 &&
         rows + cols + depth >= EIGEN_GEMM_TO_COEFFBASED_THRESHOLD;
}

// Grows `pack` to what a blocked product or right triangular solve of these sizes needs.
template <class S, bool kTrsm>
void ReservePack(Index rows, Index cols, Index depth, PackSpace& pack) {
  if (!kTrsm && !BlockedProduct(rows, cols, depth)) return;
  OwnedBlocking<S, kTrsm>(rows, cols, depth).Attach(pack);
}

template <class S>
void ProductTransposedIntoImpl(const Eigen::Ref<const Mat<S>>& X, Index a0, Index c0, Eigen::Ref<Mat<S>> D,
                               PackSpace& pack) {
  const Index rows = D.rows(), cols = D.cols(), depth = X.rows();
  const auto A = X.middleCols(a0, rows);
  const auto B = X.middleCols(c0, cols);
  if (!BlockedProduct(rows, cols, depth)) {
    D.noalias() = A.transpose() * B;
    return;
  }
  D.setZero();
  OwnedBlocking<S, false> blocking(rows, cols, depth);
  blocking.Attach(pack);
  Eigen::internal::general_matrix_matrix_product<Index, S, Eigen::RowMajor, false, S, Eigen::ColMajor,
                                                 false, Eigen::ColMajor, 1>::run(
      rows, cols, depth, A.data(), X.outerStride(), B.data(), X.outerStride(), D.data(), 1,
      D.outerStride(), S(1), blocking, nullptr);
}

template <class S>
void GramLowerImpl(const Mat<S>& X, Mat<S>& G, std::vector<Tile>& tiles, ThreadTeam* team, PackSpace* pack) {
  tiles.clear();
  AppendLowerTiles(0, X.cols(), tiles);
  SortTiles(tiles);
  ParallelFor(team, static_cast<Index>(tiles.size()), [&](Index i, int slot) {
    const Tile& t = tiles[i];
    ProductTransposedInto(X, t.r0, t.c0, G.block(t.r0, t.c0, t.rows, t.cols), pack[slot]);
  });
}

// In-place lower Cholesky of the n × n diagonal block of G at (off, off) (CholeskyLower).
// Returns −1, or the index (relative to off) of the first pivot that is not positive.
Index CholeskyRecursive(MatrixXd& G, Index off, Index n, std::vector<Tile>& tiles, ThreadTeam* team,
                        PackSpace* pack) {
  if (n <= kCholeskyLeaf) {
    auto block = G.block(off, off, n, n);
    return Eigen::internal::llt_inplace<double, Eigen::Lower>::blocked(block);
  }
  const Index n1 = SplitPoint(n), n2 = n - n1;
  const Index info = CholeskyRecursive(G, off, n1, tiles, team, pack);
  if (info >= 0) return info;
  SolveRightLowerTransposed(G.block(off, off, n1, n1), G.block(off + n1, off, n2, n1), team, pack);
  tiles.clear();
  AppendLowerTiles(0, n2, tiles);
  SortTiles(tiles);
  const auto L21 = G.block(off + n1, off, n2, n1);
  ParallelFor(team, static_cast<Index>(tiles.size()), [&](Index i, int slot) {
    const Tile& t = tiles[i];
    SubtractProductTransposed(L21.middleRows(t.r0, t.rows), L21.middleRows(t.c0, t.cols),
                              G.block(off + n1 + t.r0, off + n1 + t.c0, t.rows, t.cols), pack[slot]);
  });
  const Index info2 = CholeskyRecursive(G, off + n1, n2, tiles, team, pack);
  return info2 >= 0 ? n1 + info2 : -1;
}

template <class S>
void CholeskySolveInPlaceImpl(const Mat<S>& L, Eigen::Matrix<S, Eigen::Dynamic, 1>& v) {
  L.template triangularView<Eigen::Lower>().solveInPlace(v);
  L.template triangularView<Eigen::Lower>().adjoint().solveInPlace(v);
}

template <class From, class To>
void CopyLowerImpl(const From& from, To& to, ThreadTeam* team) {
  using ToScalar = typename To::Scalar;
  const Index p = from.cols(), nc = ChunkCount(p, kMinColChunk);
  ParallelFor(static_cast<double>(p * p) >= kParallelPass ? team : nullptr, nc, [&](Index i) {
    for (Index j = ChunkBegin(p, nc, i), e = ChunkBegin(p, nc, i + 1); j < e; ++j)
      to.col(j).tail(p - j) = from.col(j).tail(p - j).template cast<ToScalar>();
  });
}

// Row blocks of the fused pass. 128 rows measured best on AVX-512 cores (n = 20: 0.34 ms a
// pass, as fast as two streaming passes; n = 40: 13.8 ms against 14.7 ms); blocks sized to stay
// in L2 (32 or 8 rows) were slower (0.45 ms, 19 ms): short strided columns.
constexpr Index kFusedBlockRows = 128;

}  // namespace

Index SplitPoint(Index n) {
  const Index h = ((n / 2 + 7) / 8) * 8;
  return std::clamp<Index>(h, 1, n - 1);
}

void AppendLowerTiles(Index off, Index n, std::vector<Tile>& tiles) {
  if (n <= kDiagonalTile) {
    tiles.push_back({off, off, n, n});
    return;
  }
  const Index n1 = SplitPoint(n), n2 = n - n1;
  AppendRect(off + n1, off, n2, n1, tiles);
  AppendLowerTiles(off, n1, tiles);
  AppendLowerTiles(off + n1, n2, tiles);
}

bool LargePass(const MatrixXd& Phi) {
  return static_cast<double>(Phi.rows()) * static_cast<double>(Phi.cols()) >= kParallelPass;
}

void ProductTransposedInto(const Eigen::Ref<const MatrixXd>& X, Index a0, Index c0, Eigen::Ref<MatrixXd> D,
                           PackSpace& pack) {
  ProductTransposedIntoImpl<double>(X, a0, c0, D, pack);
}
void ProductTransposedInto(const Eigen::Ref<const MatrixXf>& X, Index a0, Index c0, Eigen::Ref<MatrixXf> D,
                           PackSpace& pack) {
  ProductTransposedIntoImpl<float>(X, a0, c0, D, pack);
}

void SubtractProductTransposed(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B,
                               Eigen::Ref<MatrixXd> D, PackSpace& pack) {
  const Index rows = D.rows(), cols = D.cols(), depth = A.cols();
  if (!BlockedProduct(rows, cols, depth)) {
    D.noalias() -= A * B.transpose();
    return;
  }
  OwnedBlocking<double, false> blocking(rows, cols, depth);
  blocking.Attach(pack);
  Eigen::internal::general_matrix_matrix_product<Index, double, Eigen::ColMajor, false, double, Eigen::RowMajor,
                                                 false, Eigen::ColMajor, 1>::run(
      rows, cols, depth, A.data(), A.outerStride(), B.data(), B.outerStride(), D.data(), 1,
      D.outerStride(), -1.0, blocking, nullptr);
}

void SolveRightLowerTransposedBlock(const Eigen::Ref<const MatrixXd>& L, Eigen::Ref<MatrixXd> X, PackSpace& pack) {
  const Index n = L.rows();
  if (n == 0) return;
  if constexpr (!kOwnPacking) {
    L.triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(X);
  } else {
    OwnedBlocking<double, true> blocking(X.rows(), n, n);
    blocking.Attach(pack);
    Eigen::internal::triangular_solve_matrix<double, Index, Eigen::OnTheRight, Eigen::Upper, false,
                                             Eigen::RowMajor, Eigen::ColMajor, 1>::run(
        n, X.rows(), L.data(), L.outerStride(), X.data(), 1, X.outerStride(), blocking);
  }
}

void GramLower(const MatrixXd& X, MatrixXd& G, std::vector<Tile>& tiles, ThreadTeam* team, PackSpace* pack) {
  GramLowerImpl<double>(X, G, tiles, team, pack);
}
void GramLower(const MatrixXf& X, MatrixXf& G, std::vector<Tile>& tiles, ThreadTeam* team, PackSpace* pack) {
  GramLowerImpl<float>(X, G, tiles, team, pack);
}

Index CholeskyLower(MatrixXd& G, std::vector<Tile>& tiles, ThreadTeam* team, PackSpace* pack) {
  return CholeskyRecursive(G, 0, G.rows(), tiles, G.rows() >= kParallelCholesky ? team : nullptr, pack);
}

void SolveRightLowerTransposed(const Eigen::Ref<const MatrixXd>& L, Eigen::Ref<MatrixXd> X, ThreadTeam* team,
                               PackSpace* pack) {
  const Index m = X.rows(), nc = ChunkCount(m, kMinRowChunk);
  ParallelFor(team, nc, [&](Index i, int slot) {
    const Index b = ChunkBegin(m, nc, i), e = ChunkBegin(m, nc, i + 1);
    SolveRightLowerTransposedBlock(L, X.middleRows(b, e - b), pack[slot]);
  });
}

void CholeskySolveInPlace(const MatrixXd& L, VectorXd& v) { CholeskySolveInPlaceImpl<double>(L, v); }
void CholeskySolveInPlace(const MatrixXf& L, VectorXf& v) { CholeskySolveInPlaceImpl<float>(L, v); }

void CopyLower(const MatrixXf& from, MatrixXd& to, ThreadTeam* team) { CopyLowerImpl(from, to, team); }
void CopyLower(const MatrixXd& from, MatrixXf& to, ThreadTeam* team) { CopyLowerImpl(from, to, team); }

void ScaleColumns(MatrixXd& Phi, const VectorXd& s, ThreadTeam* team) {
  const Index p = Phi.cols(), nc = ChunkCount(p, kMinColChunk);
  ParallelFor(team, nc, [&](Index i) {
    const Index b = ChunkBegin(p, nc, i), e = ChunkBegin(p, nc, i + 1);
    Phi.middleCols(b, e - b).array().rowwise() *= s.segment(b, e - b).transpose().array();
  });
}

void MultiplyTransposed(const MatrixXd& Phi, const VectorXd& v, VectorXd& out, ThreadTeam* team) {
  if (!LargePass(Phi)) team = nullptr;
  const Index p = Phi.cols(), nc = ChunkCount(p, kMinColChunk);
  ParallelFor(team, nc, [&](Index i) {
    const Index b = ChunkBegin(p, nc, i), e = ChunkBegin(p, nc, i + 1);
    out.segment(b, e - b).noalias() = Phi.middleCols(b, e - b).transpose() * v;
  });
}

void Residual(const MatrixXd& Phi, const VectorXd& theta, const VectorXd& y, VectorXd& r, ThreadTeam* team) {
  if (!LargePass(Phi)) team = nullptr;
  const Index T = Phi.rows(), nc = ChunkCount(T, kMinRowChunk);
  ParallelFor(team, nc, [&](Index i) {
    const Index b = ChunkBegin(T, nc, i), e = ChunkBegin(T, nc, i + 1);
    r.segment(b, e - b) = y.segment(b, e - b);
    r.segment(b, e - b).noalias() -= Phi.middleRows(b, e - b) * theta;
  });
}

void EquilibrateToFloat(const MatrixXd& Phi, const VectorXd& y, VectorXd& inv_d, MatrixXf& Af, VectorXd& s,
                        ThreadTeam* team) {
  if (!LargePass(Phi)) team = nullptr;
  const Index p = Phi.cols(), nc = ChunkCount(p, kMinColChunk);
  ParallelFor(team, nc, [&](Index i) {
    for (Index j = ChunkBegin(p, nc, i), e = ChunkBegin(p, nc, i + 1); j < e; ++j) {
      const auto col = Phi.col(j);
      const double d = col.norm();
      const double inv = (d > 0.0 && std::isfinite(d)) ? 1.0 / d : 1.0;
      inv_d(j) = inv;
      Af.col(j) = (col * inv).cast<float>();
      s(j) = col.dot(y) * inv;
    }
  });
}

Index FusedChunkCount(Index T) { return ChunkCount(T, 64); }

void FusedNormalResidual(const MatrixXd& Phi, const VectorXd& v, const VectorXd& y, VectorXd& r, MatrixXd& partial,
                         VectorXd& s, ThreadTeam* team) {
  if (!LargePass(Phi)) team = nullptr;
  const Index T = Phi.rows(), nc = partial.cols(), m = kFusedBlockRows;
  ParallelFor(team, nc, [&](Index i) {
    auto acc = partial.col(i);
    acc.setZero();
    for (Index b = ChunkBegin(T, nc, i), e = ChunkBegin(T, nc, i + 1); b < e; b += m) {
      const Index rows = std::min(m, e - b);
      auto rb = r.segment(b, rows);
      rb = y.segment(b, rows);
      rb.noalias() -= Phi.middleRows(b, rows) * v;
      acc.noalias() += Phi.middleRows(b, rows).transpose() * rb;
    }
  });
  s = partial.col(0);
  for (Index i = 1; i < nc; ++i) s += partial.col(i);
}

void ReserveGramPacking(Index T, Index p, bool in_float, bool cholqr2, bool parallel_cholesky,
                        std::vector<PackSpace>& pack) {
  std::vector<Tile> tiles;
  AppendLowerTiles(0, p, tiles);
  for (PackSpace& slot : pack)
    for (const Tile& t : tiles) {
      ReservePack<double, false>(t.rows, t.cols, T, slot);
      if (in_float) ReservePack<float, false>(t.rows, t.cols, T, slot);
    }
  if (cholqr2)
    for (Index nc = ChunkCount(T, kMinRowChunk), i = 0; i < nc; ++i)
      for (PackSpace& slot : pack)
        ReservePack<double, true>(ChunkBegin(T, nc, i + 1) - ChunkBegin(T, nc, i), p, p, slot);
  // The recursion's sizes: the solve for L21 and the tiles of G22's update at each level.
  const std::size_t slots = parallel_cholesky ? pack.size() : std::min<std::size_t>(1, pack.size());
  const auto walk = [&](const auto& self, Index n) -> void {
    if (n <= kCholeskyLeaf) return;
    const Index n1 = SplitPoint(n), n2 = n - n1;
    self(self, n1);
    tiles.clear();
    AppendLowerTiles(0, n2, tiles);
    const Index nc = ChunkCount(n2, kMinRowChunk);
    for (std::size_t k = 0; k < slots; ++k) {
      for (Index i = 0; i < nc; ++i)
        ReservePack<double, true>(ChunkBegin(n2, nc, i + 1) - ChunkBegin(n2, nc, i), n1, n1, pack[k]);
      for (const Tile& t : tiles) ReservePack<double, false>(t.rows, t.cols, n1, pack[k]);
    }
    self(self, n2);
  };
  walk(walk, p);
}

}  // namespace epinet::gram
