// Whole output sets (core/output_set.h): the old set or the new one, one writer, no writing
// through links; a resumable set's .NAME.partial adopted with the files and directories it names,
// and kept after a failed run when asked.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "epinet/core/error.h"
#include "epinet/core/io.h"
#include "epinet/core/output_set.h"
#include "support/temp_dir.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

using test::Slurp;

class OutputSetTest : public test::TempDirTest {
 protected:
  void SetUp() override {
    test::TempDirTest::SetUp();
  }
  OutputSetOptions Resumable(bool resume) {
    OutputSetOptions o;
    o.resumable = true;
    o.resume = resume;
    o.marker = "manifest.json";
    o.resume_keeps = {"journal.jsonl", "runs"};
    return o;
  }
};

TEST_F(OutputSetTest, ReplacesTheOldSetWholeAndOnlyAtCommit) {
  const fs::path out = dir_ / "out";
  fs::create_directories(out);
  WriteFileAtomic((out / "old.txt").string(), "old\n");
  {
    OutputSet set(out.string(), "--out");
    WriteFileAtomic(set.staging() + "/new.txt", "new\n");
    EXPECT_TRUE(fs::exists(out / "old.txt"));  // nothing visible before the commit
    EXPECT_FALSE(fs::exists(out / "new.txt"));
    // A second run into the same output refuses while the first holds the lock.
    EXPECT_THROW(OutputSet(out.string(), "--out"), ConfigError);
    set.Commit();
  }
  EXPECT_FALSE(fs::exists(out / "old.txt"));
  EXPECT_EQ(Slurp(out / "new.txt"), "new\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);  // no staging, no lock
  {
    OutputSet abandoned(out.string(), "--out");
    WriteFileAtomic(abandoned.staging() + "/half.txt", "x");
  }  // no Commit: the old set stays, the staging directory goes
  EXPECT_EQ(Slurp(out / "new.txt"), "new\n");
  EXPECT_FALSE(fs::exists(out / "half.txt"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

// Runs started at once into sibling outputs under a missing parent (the shards of a job array)
// all create it, or find it created by another: every one of them commits.
TEST_F(OutputSetTest, SetsCreateASharedMissingParentConcurrently) {
  constexpr int kRuns = 8;
  for (int round = 0; round < 20; ++round) {
    const fs::path parent = dir_ / ("r" + std::to_string(round)) / "shards";
    std::atomic<int> ready{0};
    std::vector<std::string> errors(kRuns);
    std::vector<std::thread> runs;
    for (int k = 0; k < kRuns; ++k)
      runs.emplace_back([&, k] {
        ++ready;
        while (ready < kRuns) std::this_thread::yield();
        try {
          OutputSet set((parent / std::to_string(k)).string(), "--out");
          WriteFileAtomic(set.staging() + "/x.txt", std::to_string(k));
          set.Commit();
        } catch (const std::exception& e) {
          errors[k] = e.what();
        }
      });
    for (auto& t : runs) t.join();
    for (int k = 0; k < kRuns; ++k) {
      EXPECT_EQ(errors[k], "") << "round " << round << ", run " << k;
      EXPECT_EQ(Slurp(parent / std::to_string(k) / "x.txt"), std::to_string(k));
    }
  }
}

TEST_F(OutputSetTest, RefusesSymlinksFilesAndRemovesTheParentsItCreated) {
  fs::create_directories(dir_ / "real");
  fs::create_symlink(dir_ / "real", dir_ / "link");
  EXPECT_THROW(OutputSet((dir_ / "link").string(), "--out"), ConfigError);
  WriteFileAtomic((dir_ / "file").string(), "x");
  EXPECT_THROW(OutputSet((dir_ / "file").string(), "--out"), ConfigError);
  EXPECT_THROW(OutputSet("", "--out"), ConfigError);
  EXPECT_THROW(OutputFile((dir_ / "link").string(), "--out"), ConfigError);
  EXPECT_THROW(OutputFile("/dev/null", "--out"), ConfigError);
  { OutputSet unused((dir_ / "a" / "b" / "c").string(), "--out"); }
  EXPECT_FALSE(fs::exists(dir_ / "a"));
}

TEST_F(OutputSetTest, KeepPartialLeavesTheUnfinishedSetForResume) {
  const fs::path out = dir_ / "out";
  {
    OutputSet set(out.string(), "--out", Resumable(false));
    WriteFileAtomic(set.staging() + "/journal.jsonl", "a record\n");
    set.KeepPartial();
  }  // not committed (a run failed)
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(Slurp(dir_ / ".out.partial/journal.jsonl"), "a record\n");
}

TEST_F(OutputSetTest, UnfinishedSetIsRemovedWithoutKeepPartial) {
  const fs::path out = dir_ / "out";
  {
    OutputSet set(out.string(), "--out", Resumable(false));
    WriteFileAtomic(set.staging() + "/journal.jsonl", "a record\n");
  }
  EXPECT_FALSE(fs::exists(dir_ / ".out.partial"));
}

TEST_F(OutputSetTest, AdoptedPartialKeepsTheNamedFilesAndDirectoriesAlone) {
  const fs::path partial = dir_ / ".out.partial";
  fs::create_directories(partial / "runs" / "3");
  fs::create_directories(partial / "figures");
  WriteFileAtomic((partial / "journal.jsonl").string(), "a record\n");
  WriteFileAtomic((partial / "runs" / "3" / "result.json").string(), "{}");
  WriteFileAtomic((partial / "runs.csv").string(), "stale\n");
  OutputSet set((dir_ / "out").string(), "--out", Resumable(true));
  ASSERT_TRUE(set.adopted_partial());
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(set.staging())) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"journal.jsonl", "runs"}));
}

}  // namespace
}  // namespace epinet
