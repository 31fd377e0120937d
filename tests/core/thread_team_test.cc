// The thread team (core/thread_team.h): every task of a job runs exactly once on a slot of the
// team, jobs follow each other without mixing, an exception reaches the caller after the whole
// job ran, and ParallelFor without a team runs the tasks in order on the calling thread.
#include "epinet/core/thread_team.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace epinet {
namespace {

class ThreadTeamSizes : public ::testing::TestWithParam<int> {};

TEST_P(ThreadTeamSizes, SizeCountsTheCaller) {
  const int threads = GetParam();
  EXPECT_EQ(ThreadTeam(threads).size(), std::max(1, threads));
}

TEST_P(ThreadTeamSizes, EveryTaskRunsExactlyOnce) {
  ThreadTeam team(GetParam());
  for (const std::ptrdiff_t n : {0, 1, 2, 7, 1000}) {
    std::vector<std::atomic<int>> runs(static_cast<std::size_t>(n));
    ParallelFor(&team, n, [&](std::ptrdiff_t i) { runs[static_cast<std::size_t>(i)].fetch_add(1); });
    for (std::ptrdiff_t i = 0; i < n; ++i) EXPECT_EQ(runs[static_cast<std::size_t>(i)].load(), 1) << "n " << n << " i " << i;
  }
}

TEST_P(ThreadTeamSizes, TasksRunOnSlotsOfTheTeam) {
  ThreadTeam team(GetParam());
  std::vector<int> slot_of(500, -1);
  ParallelFor(&team, 500, [&](std::ptrdiff_t i, int slot) { slot_of[static_cast<std::size_t>(i)] = slot; });
  for (int slot : slot_of) {
    EXPECT_GE(slot, 0);
    EXPECT_LT(slot, team.size());
  }
}

// One thread per slot: a slot's scratch space is never shared between two threads.
TEST_P(ThreadTeamSizes, ASlotIsOneThread) {
  ThreadTeam team(GetParam());
  std::vector<std::thread::id> ids(500);
  std::vector<int> slot_of(500);
  ParallelFor(&team, 500, [&](std::ptrdiff_t i, int slot) {
    ids[static_cast<std::size_t>(i)] = std::this_thread::get_id();
    slot_of[static_cast<std::size_t>(i)] = slot;
  });
  std::vector<std::set<std::thread::id>> threads_of_slot(static_cast<std::size_t>(team.size()));
  for (std::size_t i = 0; i < ids.size(); ++i) threads_of_slot[static_cast<std::size_t>(slot_of[i])].insert(ids[i]);
  for (const auto& threads : threads_of_slot) EXPECT_LE(threads.size(), 1u);
}

// Many short jobs in a row (the solver's pattern): a helper that wakes up late never runs a
// task of the previous job or misses one of the current.
TEST_P(ThreadTeamSizes, ConsecutiveJobsDoNotMix) {
  ThreadTeam team(GetParam());
  std::vector<std::atomic<int>> sum(16);
  for (int job = 1; job <= 2000; ++job)
    ParallelFor(&team, 16, [&](std::ptrdiff_t i) { sum[static_cast<std::size_t>(i)].fetch_add(job); });
  for (const auto& s : sum) EXPECT_EQ(s.load(), 2000 * 2001 / 2);
}

TEST_P(ThreadTeamSizes, AnExceptionReachesTheCallerAfterEveryTaskRan) {
  ThreadTeam team(GetParam());
  std::atomic<int> ran{0};
  EXPECT_THROW(ParallelFor(&team, 64,
                           [&](std::ptrdiff_t i) {
                             ran.fetch_add(1);
                             if (i == 5) throw std::runtime_error("task 5");
                           }),
               std::runtime_error);
  EXPECT_EQ(ran.load(), GetParam() < 2 ? 6 : 64) << "on the team the remaining tasks still run";
}

TEST_P(ThreadTeamSizes, RunsTheNextJobAfterAnException) {
  ThreadTeam team(GetParam());
  EXPECT_THROW(ParallelFor(&team, 8, [](std::ptrdiff_t) { throw std::runtime_error("every task"); }),
               std::runtime_error);
  std::atomic<int> ran{0};
  ParallelFor(&team, 10, [&](std::ptrdiff_t) { ran.fetch_add(1); });
  EXPECT_EQ(ran.load(), 10);
}

// Run returns only once every task has returned, also those running on helpers: tasks that
// take 10 ms each, so that the helpers take some of them while the caller runs its own.
TEST_P(ThreadTeamSizes, ReturnsAfterEveryTaskReturned) {
  ThreadTeam team(GetParam());
  std::atomic<int> returned{0};
  ParallelFor(&team, 6, [&](std::ptrdiff_t) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    returned.fetch_add(1);
  });
  EXPECT_EQ(returned.load(), 6);
}

INSTANTIATE_TEST_SUITE_P(Threads, ThreadTeamSizes, ::testing::Values(0, 1, 2, 3));

TEST(ParallelFor, WithoutATeamRunsInOrderOnSlotZero) {
  std::vector<std::ptrdiff_t> order;
  std::vector<int> slots;
  ParallelFor(nullptr, 5, [&](std::ptrdiff_t i, int slot) {
    order.push_back(i);
    slots.push_back(slot);
  });
  EXPECT_EQ(order, (std::vector<std::ptrdiff_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(slots, (std::vector<int>(5, 0)));
}

TEST(ParallelFor, OneTaskRunsOnTheCallingThread) {
  ThreadTeam team(3);
  std::thread::id id;
  ParallelFor(&team, 1, [&](std::ptrdiff_t) { id = std::this_thread::get_id(); });
  EXPECT_EQ(id, std::this_thread::get_id());
}

}  // namespace
}  // namespace epinet
