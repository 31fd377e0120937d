// Atomic writes and whole output sets (core/io.h, core/output_set.h).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "epinet/core/error.h"
#include "epinet/core/io.h"
#include "epinet/core/output_set.h"
#include "epinet/core/strict.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class IoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("epinet-io-test-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// Temp file + rename: the new contents get a new inode, so a hard link to the old file keeps
// the old contents (an in-place rewrite would change both names).
TEST_F(IoTest, WriteFileAtomicGivesANewInodeAndLeavesHardLinksAlone) {
  const fs::path f = dir_ / "a.txt", link = dir_ / "a-link.txt";
  WriteFileAtomic(f.string(), "old\n");
  fs::create_hard_link(f, link);
  struct stat before {};
  ASSERT_EQ(::stat(f.c_str(), &before), 0);
  WriteFileAtomic(f.string(), "new\n");
  struct stat after {};
  ASSERT_EQ(::stat(f.c_str(), &after), 0);
  EXPECT_NE(before.st_ino, after.st_ino);
  EXPECT_EQ(Slurp(f), "new\n");
  EXPECT_EQ(Slurp(link), "old\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);  // no temp left
}

TEST_F(IoTest, WriteFileAtomicRefusesSymlinksAndDevices) {
  const fs::path target = dir_ / "target.txt", link = dir_ / "link.txt";
  WriteFileAtomic(target.string(), "kept\n");
  fs::create_symlink(target, link);
  EXPECT_THROW(WriteFileAtomic(link.string(), "x"), std::runtime_error);
  EXPECT_EQ(Slurp(target), "kept\n");
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_THROW(WriteFileAtomic("/dev/null", "x"), std::runtime_error);
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
}

TEST_F(IoTest, ReadJsonFileNamesTheKeyOfAnOverflowAndTheLineOfASyntaxError) {
  const fs::path f = dir_ / "c.json";
  WriteFileAtomic(f.string(), "{\"a\": 1,\n \"sigma2\": 1e400}\n");
  try {
    ReadJsonFile(f.string());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("\"sigma2\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(f.string()), std::string::npos) << e.what();
  }
  WriteFileAtomic(f.string(), "{\"a\": 1,\n \"b\": }\n");
  try {
    ReadJsonFile(f.string());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(f.string() + ":2:"), std::string::npos) << e.what();
  }
}

TEST_F(IoTest, OutputSetReplacesTheOldSetWholeAndOnlyAtCommit) {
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
TEST_F(IoTest, OutputSetsCreateASharedMissingParentConcurrently) {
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

TEST_F(IoTest, OutputSetRefusesSymlinksFilesAndRemovesTheParentsItCreated) {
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

TEST(StrictTest, IntegersRealsListsAndShards) {
  EXPECT_EQ(ParseInteger("42", "--n", 0, 100), 42);
  EXPECT_THROW(ParseInteger("99999999999999999999", "--seed", 0, 1LL << 62), ConfigError);
  EXPECT_THROW(ParseInteger("", "--seed", 0, 10), ConfigError);
  EXPECT_THROW(ParseInteger("1.5", "--seed", 0, 10), ConfigError);
  EXPECT_THROW(ParseInteger("12x", "--seed", 0, 100), ConfigError);
  EXPECT_DOUBLE_EQ(ParseReal("1e-3", "--eps"), 1e-3);
  EXPECT_THROW(ParseReal("nan", "--eps"), ConfigError);
  EXPECT_THROW(ParseReal("inf", "--eps"), ConfigError);
  EXPECT_THROW(ParseReal("1e400", "--eps"), ConfigError);
  EXPECT_EQ(ParseNameList("a,b", "--only"), (std::vector<std::string>{"a", "b"}));
  EXPECT_THROW(ParseNameList(",", "--only"), ConfigError);
  EXPECT_THROW(ParseNameList("a,a", "--only"), ConfigError);
  int k = 0, n = 0;
  ParseShard("2/3", "--shard", k, n);
  EXPECT_EQ(k, 2);
  EXPECT_EQ(n, 3);
  for (const char* bad : {"1/2abc", "1/2/3", "1.5/2", "0/2", "3/2", "2", "/2", "-1/2"})
    EXPECT_THROW(ParseShard(bad, "--shard", k, n), ConfigError) << bad;
  EXPECT_EQ(ClosestName("lern", {"learn", "linearize", "merge"}), "learn");
  EXPECT_EQ(ClosestName("xyzzyq", {"learn", "merge"}), "");
}

TEST(Io, CsvNumbersRoundTrip) {
  for (double v : {0.1, 1.0 / 3.0, 1e-300, -2.5e17, 123456789.0}) EXPECT_EQ(std::stod(CsvNumber(v)), v);
  EXPECT_EQ(CsvNumber(0.1), "0.1");
  EXPECT_EQ(CsvNumber(std::numeric_limits<double>::quiet_NaN()), "nan");
}

}  // namespace
}  // namespace epinet
