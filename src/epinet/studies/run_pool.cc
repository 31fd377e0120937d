#include "epinet/studies/run_pool.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <mutex>
#include <thread>

#include "epinet/core/progress.h"
#include "epinet/core/thread_team.h"
#include "epinet/learning/least_squares.h"

namespace epinet {
namespace {

std::string Eta(double s) {
  char b[32];
  if (s < 90)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else
    std::snprintf(b, sizeof b, "%.1f min", s / 60);
  return b;
}

}  // namespace

int PoolJobs(int jobs) {
  return std::max(1, jobs > 0 ? jobs : static_cast<int>(std::thread::hardware_concurrency()));
}

std::vector<std::string> RunPool(size_t count, const PoolOptions& opt, const std::function<std::string(size_t)>& run) {
  std::vector<std::string> errors(count);
  const int jobs = PoolJobs(opt.jobs);
  std::atomic<size_t> done{0};
  std::mutex print_mutex;
  const auto t0 = std::chrono::steady_clock::now();
  // On a terminal a progress bar; otherwise (a log file, a batch job) a line every tenth.
  ProgressBar bar(opt.label, static_cast<long long>(count), "runs", opt.progress);
  size_t last_printed = 0;
  auto report_progress = [&](size_t finished, const std::string& note) {
    if (!opt.progress) return;
    if (bar.active()) return bar.Update(static_cast<long long>(finished), note);
    std::lock_guard<std::mutex> lock(print_mutex);
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double eta = finished ? el / finished * (count - finished) : 0.0;
    if (finished != count && finished - last_printed < std::max<size_t>(1, count / 10)) return;
    last_printed = finished;
    std::fprintf(stderr, "%s: %-15s %zu/%zu runs, %s elapsed, ETA %s   \n", opt.label.c_str(), note.c_str(), finished,
                 count, Eta(el).c_str(), Eta(eta).c_str());
    std::fflush(stderr);
  };
  // The caller and min(jobs, count) − 1 helpers take the runs one at a time.
  ThreadTeam team(static_cast<int>(std::min<size_t>(static_cast<size_t>(jobs), count)));
  ParallelFor(&team, static_cast<std::ptrdiff_t>(count), [&](std::ptrdiff_t i) {
    // Runs already fill the cores: one thread per least-squares solve (θ does not change).
    const ScopedLstsqThreads lstsq_threads(jobs > 1 ? 1 : 0);
    const auto k = static_cast<size_t>(i);
    std::string note;
    try {
      note = run(k);
    } catch (const std::exception& e) {
      errors[k] = e.what();
      if (errors[k].empty()) errors[k] = "unknown error";
    }
    report_progress(done.fetch_add(1) + 1, note);
  });
  bar.Finish();
  return errors;
}

}  // namespace epinet
