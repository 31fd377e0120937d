// The pool of threads that `reproduce` and `sweep` run their independent runs on: each worker
// takes the next index, runs it and reports progress (a bar when stderr is a terminal, else
// nothing). Results are stored by index by the caller, so what a run writes never
// depends on the number of jobs or the order in which runs finish.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace epinet {

struct PoolOptions {
  std::string label;        // "reproduce", "sweep": the progress line's name
  int jobs = 0;             // 0 = hardware concurrency
  bool progress = true;     // false: silent (--quiet)
};

// Runs run(k) for k = 0 … count−1 on min(jobs, count) threads, the caller's included (a
// ThreadTeam, core/thread_team.h). run returns a short note for the progress line (the
// experiment, the point). An exception from run(k) is caught and its message stored in the
// returned vector at k ("" = success). Every least-squares solve inside runs on one thread when
// jobs > 1 (the runs already fill the cores).
std::vector<std::string> RunPool(size_t count, const PoolOptions& options, const std::function<std::string(size_t)>& run);

// The number of worker threads RunPool uses for `jobs` (0 = hardware concurrency).
int PoolJobs(int jobs);

}  // namespace epinet
