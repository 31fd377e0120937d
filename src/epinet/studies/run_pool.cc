#include "epinet/studies/run_pool.h"

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>

#include "epinet/core/progress.h"
#include "epinet/core/thread_team.h"
#include "epinet/learning/least_squares.h"

namespace epinet {

int PoolJobs(int jobs) {
  return std::max(1, jobs > 0 ? jobs : static_cast<int>(std::thread::hardware_concurrency()));
}

std::vector<std::string> RunPool(size_t count, const PoolOptions& opt, const std::function<std::string(size_t)>& run) {
  std::vector<std::string> errors(count);
  const int jobs = PoolJobs(opt.jobs);
  std::atomic<size_t> done{0};
  // A progress bar on a terminal only: a log file or a batch job's output gets no progress
  // lines (the summary and the tables say what ran).
  ProgressBar bar(opt.label, static_cast<long long>(count), "runs", opt.progress);
  auto report_progress = [&](size_t finished, const std::string& note) {
    if (bar.active()) bar.Update(static_cast<long long>(finished), note);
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
