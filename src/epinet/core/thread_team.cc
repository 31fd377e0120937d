#include "epinet/core/thread_team.h"

#include <limits>
#include <stdexcept>
#include <string>

namespace epinet {

ThreadTeam::ThreadTeam(int threads) {
  for (int k = 1; k < threads; ++k) helpers_.emplace_back([this, k] { HelperLoop(k); });
}

ThreadTeam::~ThreadTeam() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : helpers_) t.join();
}

void ThreadTeam::Run(std::ptrdiff_t n, Task task, void* ctx) {
  if (n <= 0) return;
  if (static_cast<std::uint64_t>(n) > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("ThreadTeam::Run: " + std::to_string(n) + " tasks, at most 2^32 - 1");
  const auto count = static_cast<std::uint32_t>(n);
  std::uint32_t gen;
  {
    std::lock_guard<std::mutex> lock(mu_);
    gen = ++generation_;
    task_ = task;
    ctx_ = ctx;
    n_ = count;
    done_.store(0, std::memory_order_relaxed);
    error_ = nullptr;
    ticket_.store(static_cast<std::uint64_t>(gen) << 32, std::memory_order_release);
  }
  wake_.notify_all();
  Work(gen, task, ctx, count, 0);
  // Wait for the tasks still running on helpers: spin briefly, then sleep.
  for (int spin = 0; spin < 4000; ++spin)
    if (done_.load(std::memory_order_acquire) == count) break;
  std::unique_lock<std::mutex> lock(mu_);
  finished_.wait(lock, [&] { return done_.load(std::memory_order_acquire) == count; });
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

// Takes tasks of job `gen` until none is left.
void ThreadTeam::Work(std::uint32_t gen, Task task, void* ctx, std::uint32_t n, int slot) {
  std::uint64_t t = ticket_.load(std::memory_order_acquire);
  while (static_cast<std::uint32_t>(t >> 32) == gen && static_cast<std::uint32_t>(t) < n) {
    if (!ticket_.compare_exchange_weak(t, t + 1, std::memory_order_acq_rel)) continue;
    try {
      task(ctx, static_cast<std::ptrdiff_t>(static_cast<std::uint32_t>(t)), slot);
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

void ThreadTeam::HelperLoop(int slot) {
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

}  // namespace epinet
