// A fixed team of threads that runs the independent tasks of one job at a time together with the
// calling thread: the least-squares solver's Gram-matrix kernels (docs/method.md §2, one short
// job after another) and the study runner's pool of learner runs (one long job).
//
// Run(n, task, ctx) calls task(ctx, i, slot) for every i in [0, n) exactly once and returns
// when all calls have returned; `slot` is the team slot of the thread that runs it (0: the
// caller, 1 … size()−1: the helpers), so a task can use per-thread scratch space. Tasks are
// handed out one at a time from a ticket that packs the job's generation with the next index:
// a helper that wakes up late can neither take a task of a later job nor delay the caller, who
// runs every task no helper has taken and then waits only for tasks that are actually running
// (a helper descheduled by other load costs only its help). An exception thrown by a task is
// rethrown by Run once every task has returned (the remaining tasks still run).
//
// Determinism: which thread runs which task depends on timing, so a caller whose result must
// not depend on the team size gives every task its own output (a block of the result, an index
// of a vector) and combines them in index order.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace epinet {

class ThreadTeam {
 public:
  // Task i of a job, run on the thread of team slot `slot`.
  using Task = void (*)(void* ctx, std::ptrdiff_t i, int slot);

  // A team of `threads` threads, the caller included: threads − 1 helpers (none for 0 or 1).
  explicit ThreadTeam(int threads);
  ~ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  int size() const { return static_cast<int>(helpers_.size()) + 1; }

  // Runs the n tasks of one job (see above); one job at a time, from one calling thread.
  // @throws std::invalid_argument if n ≥ 2³²; rethrows the first exception a task threw.
  void Run(std::ptrdiff_t n, Task task, void* ctx);

 private:
  void Work(std::uint32_t gen, Task task, void* ctx, std::uint32_t n, int slot);
  void HelperLoop(int slot);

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

// Runs f(i) — or f(i, slot) where f also takes the team slot — for i = 0 … n−1 on the team, or
// in index order on the calling thread (slot 0) when there is no team, a team of one, or fewer
// than two tasks. The same task function serves both paths.
template <class F>
void ParallelFor(ThreadTeam* team, std::ptrdiff_t n, const F& f) {
  const ThreadTeam::Task task = [](void* ctx, std::ptrdiff_t i, int slot) {
    const F& g = *static_cast<const F*>(ctx);
    if constexpr (std::is_invocable_v<const F&, std::ptrdiff_t, int>) g(i, slot); else g(i);
  };
  void* const ctx = const_cast<void*>(static_cast<const void*>(&f));
  if (team == nullptr || team->size() < 2 || n < 2) {
    for (std::ptrdiff_t i = 0; i < n; ++i) task(ctx, i, 0);
    return;
  }
  team->Run(n, task, ctx);
}

}  // namespace epinet
