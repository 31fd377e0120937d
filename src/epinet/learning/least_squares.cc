#include "epinet/learning/least_squares.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <type_traits>

namespace epinet {

const char* ToString(LstsqSolver s) {
  switch (s) {
    case LstsqSolver::kAuto: return "auto";
    case LstsqSolver::kQR: return "qr";
    case LstsqSolver::kColPivQR: return "colpiv_qr";
    case LstsqSolver::kCSNE: return "csne";
    case LstsqSolver::kCholQR2: return "cholqr2";
    case LstsqSolver::kNormal: return "normal";
    case LstsqSolver::kMixed: return "mixed";
  }
  return "unknown";
}

LstsqSolver ParseLstsqSolver(const std::string& name) {
  if (name == "auto") return LstsqSolver::kAuto;
  if (name == "qr") return LstsqSolver::kQR;
  if (name == "colpiv_qr") return LstsqSolver::kColPivQR;
  if (name == "csne") return LstsqSolver::kCSNE;
  if (name == "cholqr2") return LstsqSolver::kCholQR2;
  if (name == "normal") return LstsqSolver::kNormal;
  if (name == "mixed") return LstsqSolver::kMixed;
  throw std::invalid_argument("unknown solver \"" + name + "\" (expected one of " + LstsqSolverNames() + ")");
}

const char* LstsqSolverNames() { return "auto, qr, colpiv_qr, csne, cholqr2, normal, mixed"; }

namespace {
thread_local int t_default_threads = 0;  // ScopedLstsqThreads
}  // namespace

ScopedLstsqThreads::ScopedLstsqThreads(int threads) : previous_(t_default_threads) {
  if (threads < 0) throw std::invalid_argument("ScopedLstsqThreads: threads must be >= 0");
  t_default_threads = threads;
}
ScopedLstsqThreads::~ScopedLstsqThreads() { t_default_threads = previous_; }

namespace lstsq_internal {

// A fixed set of helper threads that run the tasks of one job together with the calling thread.
//
// Run(n, task, ctx) calls task(ctx, i) for every i in [0, n) exactly once and returns when all
// calls have returned. Tasks are handed out one at a time from a ticket that packs the job's
// generation with the next index, so a helper that wakes up late can neither take a task of a
// later job nor delay the caller: the caller runs every task no helper has taken and then waits
// only for tasks that are actually running. An exception thrown by a task is rethrown by Run
// (the remaining tasks still run).
class TaskTeam {
 public:
  // Task i of a job, run on the thread of team slot `slot` (0: the caller, 1…: the helpers).
  using Task = void (*)(void* ctx, Eigen::Index i, int slot);

  explicit TaskTeam(int threads) {
    for (int k = 1; k < threads; ++k) helpers_.emplace_back([this, k] { HelperLoop(k); });
  }
  ~TaskTeam() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : helpers_) t.join();
  }
  TaskTeam(const TaskTeam&) = delete;
  TaskTeam& operator=(const TaskTeam&) = delete;

  int size() const { return static_cast<int>(helpers_.size()) + 1; }

  void Run(Eigen::Index n, Task task, void* ctx) {
    if (n <= 0) return;
    std::uint32_t gen;
    {
      std::lock_guard<std::mutex> lock(mu_);
      gen = ++generation_;
      task_ = task;
      ctx_ = ctx;
      n_ = static_cast<std::uint32_t>(n);
      done_.store(0, std::memory_order_relaxed);
      error_ = nullptr;
      ticket_.store(static_cast<std::uint64_t>(gen) << 32, std::memory_order_release);
    }
    wake_.notify_all();
    Work(gen, task, ctx, static_cast<std::uint32_t>(n), 0);
    // Wait for the tasks still running on helpers: spin briefly, then sleep.
    for (int spin = 0; spin < 4000; ++spin)
      if (done_.load(std::memory_order_acquire) == n) break;
    std::unique_lock<std::mutex> lock(mu_);
    finished_.wait(lock, [&] { return done_.load(std::memory_order_acquire) == n; });
    if (error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
  }

 private:
  // Takes tasks of job `gen` until none is left.
  void Work(std::uint32_t gen, Task task, void* ctx, std::uint32_t n, int slot) {
    std::uint64_t t = ticket_.load(std::memory_order_acquire);
    while (static_cast<std::uint32_t>(t >> 32) == gen && static_cast<std::uint32_t>(t) < n) {
      if (!ticket_.compare_exchange_weak(t, t + 1, std::memory_order_acq_rel)) continue;
      try {
        task(ctx, static_cast<Eigen::Index>(static_cast<std::uint32_t>(t)), slot);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu_);
        if (!error_) error_ = std::current_exception();
      }
      if (done_.fetch_add(1, std::memory_order_acq_rel) + 1 == n) {
        std::lock_guard<std::mutex> lock(mu_);
        finished_.notify_one();
      }
      t = ticket_.load(std::memory_order_acquire);
    }
  }

  void HelperLoop(int slot) {
    std::uint32_t seen = 0;
    for (;;) {
      Task task;
      void* ctx;
      std::uint32_t gen, n;
      {
        std::unique_lock<std::mutex> lock(mu_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        gen = seen = generation_;
        task = task_;
        ctx = ctx_;
        n = n_;
      }
      Work(gen, task, ctx, n, slot);
    }
  }

  std::vector<std::thread> helpers_;
  std::mutex mu_;
  std::condition_variable wake_;      // helpers: a new job or stop
  std::condition_variable finished_;  // caller: the last task returned
  bool stop_ = false;
  std::uint32_t generation_ = 0;  // the current job (guarded by mu_, like the next three)
  Task task_ = nullptr;
  void* ctx_ = nullptr;
  std::uint32_t n_ = 0;
  std::atomic<std::uint64_t> ticket_{0};  // generation << 32 | next task index
  std::atomic<std::uint32_t> done_{0};    // tasks of the current job that have returned
  std::exception_ptr error_;              // guarded by mu_
};

}  // namespace lstsq_internal

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::MatrixXf;
using Eigen::VectorXf;
using Eigen::VectorXd;
using lstsq_internal::TaskTeam;
using lstsq_internal::Tile;

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxCorrections = 5;

// ---------------------------------------------------------------------------------------------
// Deterministic parallel kernels.
//
// Every kernel splits its result into blocks ("tiles", row or column chunks) whose layout is a
// function of the problem's dimensions only. Each block is computed by one sequential Eigen (or
// BLAS) call, so every entry sees the same sequence of floating-point operations whichever
// thread runs it and however many threads there are.
// ---------------------------------------------------------------------------------------------

// Sizes of the decomposition. Any values give correct results, but θ's last bits depend on them
// (not on the thread count). Chosen on this machine's AVX-512 cores, where the time of the Gram
// matrix was flat within the noise for diagonal tiles of 48…192 and rectangles of 256…1024.
constexpr Index kDiagonalTile = 96;    // diagonal blocks of a symmetric product: one GEMM
constexpr Index kMaxRectTile = 512;    // off-diagonal blocks are cut to at most this
constexpr Index kCholeskyLeaf = 128;   // recursive Cholesky: sequential below this size
constexpr Index kMinRowChunk = 256;    // row chunks of Φ (matrix-vector, triangular solves)
constexpr Index kMinColChunk = 64;     // column chunks of Φ (Φᵀv)
constexpr int kMaxChunks = 16;
// Below these sizes a step runs on the calling thread alone (same decomposition, same bits).
// The Cholesky factorisation is a chain of short dependent steps, each of which must wait for
// the blocks a helper holds (a whole time slice if other load preempts it): a second thread
// gains nothing below p ≈ 512 (measured). The passes over Φ are bound by memory bandwidth:
// nothing to gain at n = 20 (T·p = 2e6, measured), some at n = 40 (2.5e7).
constexpr Index kParallelCholesky = 512;   // p: the recursive Cholesky's parallel steps
constexpr double kParallelPass = 8e6;      // T·p: matrix-vector passes over Φ

// [begin, end) of chunk i of n items cut into `count` nearly equal chunks.
inline Index ChunkBegin(Index n, Index count, Index i) { return (n * i) / count; }

Index ChunkCount(Index n, Index min_chunk) {
  return std::clamp<Index>(n / min_chunk, 1, kMaxChunks);
}

// The split of a diagonal block of size n: the first part rounded to a multiple of 8.
Index SplitPoint(Index n) {
  const Index h = ((n / 2 + 7) / 8) * 8;
  return std::clamp<Index>(h, 1, n - 1);
}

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

// Tiles covering the lower triangle of the n × n diagonal block at (off, off): recursive
// halving, the off-diagonal rectangle of each level cut by AppendRect, diagonal leaves of at
// most kDiagonalTile computed as full squares (their strict upper part is never read).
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

// Largest tiles first, for the dynamic schedule (the order does not affect the result).
void SortTiles(std::vector<Tile>& tiles) {
  std::sort(tiles.begin(), tiles.end(), [](const Tile& a, const Tile& b) {
    const Index ca = a.rows * a.cols, cb = b.rows * b.cols;
    if (ca != cb) return ca > cb;
    return a.r0 != b.r0 ? a.r0 < b.r0 : a.c0 < b.c0;
  });
}

// Runs f(0), …, f(n − 1) on the team (or inline when there is none); f(i, slot) where f also
// takes the team slot of the thread that runs it (0 when inline).
template <class F>
void ParallelFor(TaskTeam* team, Index n, const F& f) {
  const TaskTeam::Task task = [](void* ctx, Index i, int slot) {
    const F& g = *static_cast<const F*>(ctx);
    if constexpr (std::is_invocable_v<const F&, Index, int>) g(i, slot); else g(i);
  };
  void* const ctx = const_cast<void*>(static_cast<const void*>(&f));
  if (team == nullptr || team->size() < 2 || n < 2) {
    for (Index i = 0; i < n; ++i) task(ctx, i, 0);
    return;
  }
  team->Run(n, task, ctx);
}

// ---------------------------------------------------------------------------------------------
// Packing buffers owned by the workspace.
//
// Eigen's matrix products and triangular solves pack blocks of their operands into buffers that
// they take from malloc on every call once a buffer exceeds 128 KiB (the Gram matrix's tiles at
// n = 20 need ≈ 1 MiB each). Memory fresh from the kernel costs a page fault per 4 KiB on first
// touch, ≈ 9 µs a page on the virtual machines measured here, and glibc hands part of the heap
// back between solves: a process's first n = 20 solve took 2200 faults (its Gram matrix 28.5 ms
// against 16 ms later) and its second 450. The kernels below call Eigen's own routines with the blocking
// sizes Eigen chooses for the same expression, so every entry sees the same operations (θ is
// bit-identical to the plain expressions), but on buffers owned by the LeastSquares object: one
// pair per team slot, sized and touched by Reserve, grown where a solve needs more. Other Eigen
// versions use the plain expressions.
// ---------------------------------------------------------------------------------------------
#if EIGEN_WORLD_VERSION == 3 && EIGEN_MAJOR_VERSION == 4
constexpr bool kOwnPacking = true;
#else
constexpr bool kOwnPacking = false;
#endif

// The packing buffers of one team slot's thread.
using PackSpace = lstsq_internal::PackSpace;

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

// D = Aᵀ B (A: T × rows, B: T × cols, both blocks of the same column-major matrix X), as
// `D.noalias() = A.transpose() * B` computes it.
template <class Mat, class Dst>
void ProductTransposedInto(const Mat& X, Index a0, Index c0, Dst&& D, PackSpace& pack) {
  using S = typename Mat::Scalar;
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

// D −= A Bᵀ (A: rows × k, B: cols × k, column-major blocks), as `D.noalias() -= A *
// B.transpose()` computes it.
template <class ABlock, class Dst>
void SubtractProductTransposed(const ABlock& A, const ABlock& B, Dst&& D, PackSpace& pack) {
  using S = typename ABlock::Scalar;
  const Index rows = D.rows(), cols = D.cols(), depth = A.cols();
  if (!BlockedProduct(rows, cols, depth)) {
    D.noalias() -= A * B.transpose();
    return;
  }
  OwnedBlocking<S, false> blocking(rows, cols, depth);
  blocking.Attach(pack);
  Eigen::internal::general_matrix_matrix_product<Index, S, Eigen::ColMajor, false, S, Eigen::RowMajor,
                                                 false, Eigen::ColMajor, 1>::run(
      rows, cols, depth, A.data(), A.outerStride(), B.data(), B.outerStride(), D.data(), 1,
      D.outerStride(), S(-1), blocking, nullptr);
}

// X := X L⁻ᵀ (L: n × n lower triangular, X: rows × n, column-major blocks), as
// `L.triangularView<Lower>().transpose().solveInPlace<OnTheRight>(X)` computes it.
template <class LBlock, class XBlock>
void SolveRightLowerTransposedBlock(const LBlock& L, XBlock&& X, PackSpace& pack) {
  using S = typename LBlock::Scalar;
  const Index n = L.rows();
  if (n == 0) return;
  if constexpr (!kOwnPacking) {
    L.template triangularView<Eigen::Lower>().transpose().template solveInPlace<Eigen::OnTheRight>(X);
  } else {
    OwnedBlocking<S, true> blocking(X.rows(), n, n);
    blocking.Attach(pack);
    Eigen::internal::triangular_solve_matrix<S, Index, Eigen::OnTheRight, Eigen::Upper, false,
                                             Eigen::RowMajor, Eigen::ColMajor, 1>::run(
        n, X.rows(), L.data(), L.outerStride(), X.data(), 1, X.outerStride(), blocking);
  }
}

bool LargePass(const MatrixXd& Phi) {
  return static_cast<double>(Phi.rows()) * static_cast<double>(Phi.cols()) >= kParallelPass;
}

// out = Φᵀ v (column chunks).
void MultiplyTransposed(const MatrixXd& Phi, const VectorXd& v, VectorXd& out, TaskTeam* team) {
  if (!LargePass(Phi)) team = nullptr;
  const Index p = Phi.cols(), nc = ChunkCount(p, kMinColChunk);
  ParallelFor(team, nc, [&](Index i) {
    const Index b = ChunkBegin(p, nc, i), e = ChunkBegin(p, nc, i + 1);
    out.segment(b, e - b).noalias() = Phi.middleCols(b, e - b).transpose() * v;
  });
}

// r = y − Φ θ (row chunks).
void Residual(const MatrixXd& Phi, const VectorXd& theta, const VectorXd& y, VectorXd& r,
              TaskTeam* team) {
  if (!LargePass(Phi)) team = nullptr;
  const Index T = Phi.rows(), nc = ChunkCount(T, kMinRowChunk);
  ParallelFor(team, nc, [&](Index i) {
    const Index b = ChunkBegin(T, nc, i), e = ChunkBegin(T, nc, i + 1);
    r.segment(b, e - b) = y.segment(b, e - b);
    r.segment(b, e - b).noalias() -= Phi.middleRows(b, e - b) * theta;
  });
}

// Lower triangle of G = XᵀX (X: T × p), in X's precision.
template <class Mat>
void GramLower(const Mat& X, Mat& G, std::vector<Tile>& tiles, TaskTeam* team, PackSpace* pack) {
  tiles.clear();
  AppendLowerTiles(0, X.cols(), tiles);
  SortTiles(tiles);
  ParallelFor(team, static_cast<Index>(tiles.size()), [&](Index i, int slot) {
    const Tile& t = tiles[i];
    ProductTransposedInto(X, t.r0, t.c0, G.block(t.r0, t.c0, t.rows, t.cols), pack[slot]);
  });
}

// The mixed-precision method's first pass over Φ, one column at a time (column chunks): the
// equilibration D = diag(‖φ_j‖) (the rule of LeastSquares::Equilibrate), A_f = fl₃₂(Φ D⁻¹) and
// s = D⁻¹ Φᵀ y in double. Each column is read from memory once (it stays in L1/L2 for the
// three uses).
void EquilibrateToFloat(const MatrixXd& Phi, const VectorXd& y, VectorXd& inv_d, MatrixXf& Af,
                        VectorXd& s, TaskTeam* team) {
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

// Row blocks of the fused pass. 128 rows measured best on this machine's AVX-512 cores (n = 20:
// 0.34 ms a pass, as fast as two streaming passes; n = 40: 13.8 ms against 14.7 ms); blocks
// sized to stay in L2 (32 or 8 rows) were slower (0.45 ms, 19 ms): short strided columns.
Index FusedBlockRows(Index) { return 128; }

// s = Φᵀ(y − Φ v) in one pass over Φ: row chunks (a layout that depends on T only), each a run
// of row blocks accumulated in order into its own column of `partial`; the chunks' sums are
// added in chunk order.
void FusedNormalResidual(const MatrixXd& Phi, const VectorXd& v, const VectorXd& y, VectorXd& r,
                         MatrixXd& partial, VectorXd& s, TaskTeam* team) {
  if (!LargePass(Phi)) team = nullptr;
  const Index T = Phi.rows(), nc = partial.cols(), m = FusedBlockRows(Phi.cols());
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

// Chunks of the fused pass for T rows.
Index FusedChunkCount(Index T) { return ChunkCount(T, 64); }

// X := X L⁻ᵀ (row chunks), L lower triangular (the leading n × n block of `L`).
template <class LType, class XType>
void SolveRightLowerTransposed(const LType& L, XType&& X, TaskTeam* team, PackSpace* pack) {
  const Index m = X.rows(), nc = ChunkCount(m, kMinRowChunk);
  ParallelFor(team, nc, [&](Index i, int slot) {
    const Index b = ChunkBegin(m, nc, i), e = ChunkBegin(m, nc, i + 1);
    SolveRightLowerTransposedBlock(L, X.middleRows(b, e - b), pack[slot]);
  });
}

// In-place lower Cholesky of the n × n diagonal block of G at (off, off), right-looking and
// recursive: L11 = chol(G11), L21 = G21 L11⁻ᵀ, G22 −= L21 L21ᵀ, L22 = chol(G22). Returns −1, or
// the index (relative to off) of the first pivot that is not positive.
template <class Mat>
Index CholeskyRecursive(Mat& G, Index off, Index n, std::vector<Tile>& tiles, TaskTeam* team,
                        PackSpace* pack) {
  if (n <= kCholeskyLeaf) {
    auto block = G.block(off, off, n, n);
    return Eigen::internal::llt_inplace<typename Mat::Scalar, Eigen::Lower>::blocked(block);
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

// Lower Cholesky factor of G in place; −1 on success, else the first non-positive pivot.
template <class Mat>
Index CholeskyLower(Mat& G, std::vector<Tile>& tiles, TaskTeam* team, PackSpace* pack) {
  return CholeskyRecursive(G, 0, G.rows(), tiles, G.rows() >= kParallelCholesky ? team : nullptr,
                           pack);
}

// Grows every slot's buffers to what the kernels above need for a T × p problem: the Gram
// matrix (in double and, for the mixed path, in float), CholeskyQR2's Q₁ = Φ R⁻¹ and the
// Cholesky factorisation's steps (for each slot, since the dynamic schedule can give any task to
// any thread; without a team, slot 0's).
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

// v := (L Lᵀ)⁻¹ v.
template <class Mat, class Vec>
void CholeskySolveInPlace(const Mat& L, Vec& v) {
  L.template triangularView<Eigen::Lower>().solveInPlace(v);
  L.template triangularView<Eigen::Lower>().adjoint().solveInPlace(v);
}

}  // namespace

// ---------------------------------------------------------------------------------------------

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
  ReserveGramPacking(T, p, in_float, cholqr2, p >= kParallelCholesky, pack_);
  packed_ = {T, p, in_float || (same && packed_.in_float), cholqr2 || (same && packed_.cholqr2)};
}

TaskTeam* LeastSquares::Team() {
  if (pack_.size() < static_cast<std::size_t>(threads_)) pack_.resize(threads_);
  if (threads_ < 2) return nullptr;
  if (!team_) team_ = std::make_unique<TaskTeam>(threads_);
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
    partial_.setZero(p, FusedChunkCount(T));
  }
  tiles_.clear();
  AppendLowerTiles(0, p, tiles_);  // the longest task list of a solve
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
  TaskTeam* const team = Team();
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
  TaskTeam* const team = Team();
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
  TaskTeam* const team = Team();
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
    Residual(Phi, vec_p_, y, rhs_, team);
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
  if (automatic && !converged) {
    diag_.fallback = "the semi-normal corrections did not converge";
    return false;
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
  TaskTeam* const team = Team();
  const auto t0 = Clock::now();
  af_.resize(T, p);
  gram_f_.resize(p, p);
  vec_f_.resize(p);
  vec_p_.resize(p);
  vec_p2_.resize(p);
  rhs_.resize(T);
  partial_.resize(p, FusedChunkCount(T));
  const VectorXd& inv_d = scale_;
  EquilibrateToFloat(Phi, y, scale_, af_, vec_p_, team);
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
  {
    const Index nc = ChunkCount(p, kMinColChunk);
    ParallelFor(p * p >= kParallelPass ? team : nullptr, nc, [&](Index i) {
      for (Index j = ChunkBegin(p, nc, i), e = ChunkBegin(p, nc, i + 1); j < e; ++j)
        gram_.col(j).tail(p - j) = gram_f_.col(j).tail(p - j).cast<double>();
    });
  }
  const Index info = CholeskyLower(gram_, tiles_, team, pack_.data());
  if (info < 0) {
    const Index nc = ChunkCount(p, kMinColChunk);
    ParallelFor(p * p >= kParallelPass ? team : nullptr, nc, [&](Index i) {
      for (Index j = ChunkBegin(p, nc, i), e = ChunkBegin(p, nc, i + 1); j < e; ++j)
        gram_f_.col(j).tail(p - j) = gram_.col(j).tail(p - j).cast<float>();
    });
  }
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
      FusedNormalResidual(Phi, delta, y, rhs_, partial_, s, team);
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
  TaskTeam* const team = Team();
  const VectorXd& inv_d = scale_;
  // A = Φ D⁻¹, Q₁ = A R₁⁻¹ = A L₁⁻ᵀ, in place.
  {
    const Index nc = ChunkCount(p, kMinColChunk);
    ParallelFor(team, nc, [&](Index i) {
      const Index b = ChunkBegin(p, nc, i), e = ChunkBegin(p, nc, i + 1);
      Phi.middleCols(b, e - b).array().rowwise() *= inv_d.segment(b, e - b).transpose().array();
    });
  }
  SolveRightLowerTransposed(gram_, Phi, team, pack_.data());
  // Q₁ᵀQ₁ = R₂ᵀR₂.
  gram2_.resize(p, p);
  GramLower(Phi, gram2_, tiles_, team, pack_.data());
  const Index info = CholeskyLower(gram2_, tiles_, team, pack_.data());
  if (info >= 0 || !gram2_.diagonal().allFinite()) {
    out_.full_rank = false;  // cannot happen for cond(R₁) ≲ u^{-1/2}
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
