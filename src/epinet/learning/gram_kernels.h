// The kernels of the Gram-matrix least-squares solvers (least_squares.h, docs/method.md §2):
//
//     G = XᵀX (lower triangle, in X's precision),   G = LLᵀ (recursive Cholesky, in place),
//     X := X L⁻ᵀ,   v := (LLᵀ)⁻¹ v,   Φᵀv,   r = y − Φθ,   s = Φᵀ(y − Φv) (one pass),
//     D = diag(‖φ_j‖), A₃₂ = fl₃₂(Φ D⁻¹), D⁻¹Φᵀy (the mixed path's first pass).
//
// Internal to the learning layer: least_squares.cc and its tests use it; it is not part of the
// umbrella header.
//
// Determinism. Every kernel splits its result into blocks ("tiles", row or column chunks) whose
// layout is a function of the problem's dimensions only, and computes each block with one
// sequential Eigen call on a ThreadTeam (core/thread_team.h), so every entry sees the same
// sequence of floating-point operations whichever thread runs it and however many threads
// there are. Below kParallelCholesky / kParallelPass a kernel runs on the calling thread alone
// (same decomposition, same bits).
//
// Packing buffers. Eigen's matrix products and triangular solves pack blocks of their operands
// into buffers that they take from malloc on every call once a buffer exceeds 128 KiB (the Gram
// matrix's tiles at n = 20 need ≈ 1 MiB each). Memory fresh from the kernel costs a page fault
// per 4 KiB on first touch (≈ 9 µs a page on the virtual machines measured), and glibc hands
// part of the heap back between solves. The product kernels below call Eigen's own routines with
// the blocking sizes Eigen chooses for the same expression, so every entry sees the same
// operations as the plain expression (bit-identical), but on buffers the caller owns: one
// PackSpace per team slot, sized by ReserveGramPacking, grown where a call needs more. Other
// Eigen versions than 3.4 use the plain expressions (kOwnPacking false).
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <vector>

#include "epinet/core/thread_team.h"

namespace epinet::gram {

using Eigen::Index;

// A block of a symmetric result computed by one sequential matrix-product call.
struct Tile {
  Index r0, c0, rows, cols;
};

// Packing buffers of Eigen's product kernels for one thread of the team (raw aligned storage).
struct PackSpace {
  Eigen::VectorXd a, b;
};

#if EIGEN_WORLD_VERSION == 3 && EIGEN_MAJOR_VERSION == 4
inline constexpr bool kOwnPacking = true;
#else
inline constexpr bool kOwnPacking = false;
#endif

// Sizes of the decomposition. Any values give correct results, but θ's last bits depend on them
// (not on the thread count). Chosen on AVX-512 cores, where the time of the Gram matrix was
// flat within the noise for diagonal tiles of 48…192 and rectangles of 256…1024.
inline constexpr Index kDiagonalTile = 96;   // diagonal blocks of a symmetric product: one GEMM
inline constexpr Index kMaxRectTile = 512;   // off-diagonal blocks are cut to at most this
inline constexpr Index kCholeskyLeaf = 128;  // recursive Cholesky: sequential below this size
inline constexpr Index kMinRowChunk = 256;   // row chunks of Φ (matrix-vector, triangular solves)
inline constexpr Index kMinColChunk = 64;    // column chunks of Φ (Φᵀv)
inline constexpr int kMaxChunks = 16;
// Below these sizes a step runs on the calling thread alone. The Cholesky factorisation is a
// chain of short dependent steps, each of which must wait for the blocks a helper holds (a whole
// time slice if other load preempts it): a second thread gains nothing below p ≈ 512
// (measured). The passes over Φ are bound by memory bandwidth: nothing to gain at n = 20
// (T·p = 2e6, measured), some at n = 40 (2.5e7).
inline constexpr Index kParallelCholesky = 512;  // p: the recursive Cholesky's parallel steps
inline constexpr double kParallelPass = 8e6;     // T·p: matrix-vector passes over Φ

// [begin, end) of chunk i of n items cut into `count` nearly equal chunks.
inline Index ChunkBegin(Index n, Index count, Index i) { return (n * i) / count; }
// n items in chunks of at least min_chunk, 1 … kMaxChunks of them.
inline Index ChunkCount(Index n, Index min_chunk) { return std::clamp<Index>(n / min_chunk, 1, kMaxChunks); }
// The split of a diagonal block of size n: the first part rounded to a multiple of 8.
Index SplitPoint(Index n);
// Tiles covering the lower triangle of the n × n diagonal block at (off, off): recursive
// halving, the off-diagonal rectangle of each level cut into blocks of at most kMaxRectTile,
// diagonal leaves of at most kDiagonalTile computed as full squares (their strict upper part
// is never read). Appended to `tiles`.
void AppendLowerTiles(Index off, Index n, std::vector<Tile>& tiles);
// Whether a pass over Φ is large enough to share out (T·p ≥ kParallelPass).
bool LargePass(const Eigen::MatrixXd& Phi);

// ---- One block, one sequential call, bit-identical to the plain Eigen expression -------------

// D = X₁ᵀ X₂ with X₁ = X.middleCols(a0, D.rows()), X₂ = X.middleCols(c0, D.cols()), as
// `D.noalias() = X₁.transpose() * X₂` computes it.
void ProductTransposedInto(const Eigen::Ref<const Eigen::MatrixXd>& X, Index a0, Index c0,
                           Eigen::Ref<Eigen::MatrixXd> D, PackSpace& pack);
void ProductTransposedInto(const Eigen::Ref<const Eigen::MatrixXf>& X, Index a0, Index c0,
                           Eigen::Ref<Eigen::MatrixXf> D, PackSpace& pack);
// D −= A Bᵀ (A: rows × k, B: cols × k), as `D.noalias() -= A * B.transpose()` computes it.
void SubtractProductTransposed(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                               Eigen::Ref<Eigen::MatrixXd> D, PackSpace& pack);
// X := X L⁻ᵀ (L: n × n lower triangular, X: rows × n), as
// `L.triangularView<Lower>().transpose().solveInPlace<OnTheRight>(X)` computes it.
void SolveRightLowerTransposedBlock(const Eigen::Ref<const Eigen::MatrixXd>& L, Eigen::Ref<Eigen::MatrixXd> X,
                                    PackSpace& pack);

// ---- On the team (nullptr: the calling thread); `pack` has one PackSpace per team slot -------

// Lower triangle of G = XᵀX (X: T × p, G: p × p) in tiles; `tiles` is scratch.
void GramLower(const Eigen::MatrixXd& X, Eigen::MatrixXd& G, std::vector<Tile>& tiles, ThreadTeam* team,
               PackSpace* pack);
void GramLower(const Eigen::MatrixXf& X, Eigen::MatrixXf& G, std::vector<Tile>& tiles, ThreadTeam* team,
               PackSpace* pack);
// Lower Cholesky factor G = LLᵀ in place, right-looking and recursive: L11 = chol(G11),
// L21 = G21 L11⁻ᵀ, G22 −= L21 L21ᵀ, L22 = chol(G22); the team only from kParallelCholesky on.
// Returns −1, or the index of the first pivot that is not positive (L is then valid up to it).
Index CholeskyLower(Eigen::MatrixXd& G, std::vector<Tile>& tiles, ThreadTeam* team, PackSpace* pack);
// X := X L⁻ᵀ in row chunks (L lower triangular, X: m × L.rows()).
void SolveRightLowerTransposed(const Eigen::Ref<const Eigen::MatrixXd>& L, Eigen::Ref<Eigen::MatrixXd> X,
                               ThreadTeam* team, PackSpace* pack);
// v := (LLᵀ)⁻¹ v (two sequential triangular solves).
void CholeskySolveInPlace(const Eigen::MatrixXd& L, Eigen::VectorXd& v);
void CholeskySolveInPlace(const Eigen::MatrixXf& L, Eigen::VectorXf& v);
// The lower triangle of `from` in the other precision (column chunks; the team for p² ≥
// kParallelPass).
void CopyLower(const Eigen::MatrixXf& from, Eigen::MatrixXd& to, ThreadTeam* team);
void CopyLower(const Eigen::MatrixXd& from, Eigen::MatrixXf& to, ThreadTeam* team);
// Φ := Φ diag(s) (column chunks).
void ScaleColumns(Eigen::MatrixXd& Phi, const Eigen::VectorXd& s, ThreadTeam* team);

// ---- Matrix-vector passes over Φ (the team only for LargePass(Φ)) ------------------------------

// out = Φᵀ v (column chunks).
void MultiplyTransposed(const Eigen::MatrixXd& Phi, const Eigen::VectorXd& v, Eigen::VectorXd& out, ThreadTeam* team);
// r = y − Φ θ (row chunks).
void Residual(const Eigen::MatrixXd& Phi, const Eigen::VectorXd& theta, const Eigen::VectorXd& y, Eigen::VectorXd& r,
              ThreadTeam* team);
// The mixed-precision method's first pass over Φ, one column at a time (column chunks): the
// equilibration inv_d = 1 / ‖φ_j‖ (1 for a zero or non-finite norm, the rule of every solver),
// A_f = fl₃₂(Φ D⁻¹) and s = D⁻¹ Φᵀ y in double. Each column is read from memory once.
void EquilibrateToFloat(const Eigen::MatrixXd& Phi, const Eigen::VectorXd& y, Eigen::VectorXd& inv_d,
                        Eigen::MatrixXf& Af, Eigen::VectorXd& s, ThreadTeam* team);
// Columns of `partial` FusedNormalResidual needs for T rows.
Index FusedChunkCount(Index T);
// s = Φᵀ(y − Φ v) in one pass over Φ (r = y − Φv is written too): row chunks (a layout that
// depends on T only), each a run of row blocks accumulated in order into its own column of
// `partial` (p × FusedChunkCount(T)); the chunks' sums are added in chunk order.
void FusedNormalResidual(const Eigen::MatrixXd& Phi, const Eigen::VectorXd& v, const Eigen::VectorXd& y,
                         Eigen::VectorXd& r, Eigen::MatrixXd& partial, Eigen::VectorXd& s, ThreadTeam* team);

// Grows every slot's buffers to what the kernels above need for a T × p problem: the Gram
// matrix (in double and, if in_float, in float), CholeskyQR2's Q₁ = Φ R⁻¹ (if cholqr2) and the
// Cholesky factorisation's steps (for every slot if parallel_cholesky, since the dynamic
// schedule can give any task to any thread; else slot 0's).
void ReserveGramPacking(Index T, Index p, bool in_float, bool cholqr2, bool parallel_cholesky,
                        std::vector<PackSpace>& pack);

}  // namespace epinet::gram
