// Atomic writes, JSON reading and strict parsing (core/io.h, core/strict.h).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "epinet/core/error.h"
#include "epinet/core/io.h"
#include "epinet/core/strict.h"
#include "support/temp_dir.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

using test::Slurp;

class IoTest : public test::TempDirTest {};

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

// Nesting is refused while parsing, at kMaxJsonDepth: 64 levels parse, 65 do not, and 100 000
// (which would overflow the stack of any recursive walk) give the same one-line error.
TEST_F(IoTest, JsonNestingIsLimited) {
  auto nested = [](int depth) { return std::string(depth, '[') + std::string(depth, ']'); };
  EXPECT_NO_THROW(ParseJsonText(nested(kMaxJsonDepth), "x"));
  EXPECT_THROW(ParseJsonText(nested(kMaxJsonDepth + 1), "x"), ConfigError);
  try {
    ParseJsonText("{\"a\": " + nested(100000) + "}", "grid.json");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "grid.json: JSON nested deeper than 64 levels");
  }
}

TEST_F(IoTest, ReadJsonFileAppliesTheLimits) {
  const std::string p = (dir_ / "deep.json").string();
  std::ofstream(p) << std::string(1000, '[') << std::string(1000, ']');
  EXPECT_THROW(ReadJsonFile(p), ConfigError);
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
