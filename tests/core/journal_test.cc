// The resume journal (core/journal.h, docs/journal.md): records survive reopening, a cut-off,
// edited or foreign record is dropped (its item recomputed), Compact keeps the named records in
// order.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "epinet/core/journal.h"
#include "support/temp_dir.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

using test::Slurp;

class JournalTest : public test::TempDirTest {
 protected:
  void SetUp() override {
    test::TempDirTest::SetUp();
    path_ = (dir_ / "journal.jsonl").string();
  }
  std::string path_;
};

TEST_F(JournalTest, RecordsSurviveReopening) {
  {
    Journal j(path_, "fp1");
    EXPECT_EQ(j.Find("a"), nullptr);
    j.Append("a", {{"rows", {"1,2"}}});
    j.Append("b", 42);
    j.Append("a", "replaced");
  }
  Journal j(path_, "fp1");
  ASSERT_NE(j.Find("a"), nullptr);
  EXPECT_EQ(*j.Find("a"), "replaced");  // the later record of a key wins
  EXPECT_EQ(*j.Find("b"), 42);
  EXPECT_EQ(j.counts().loaded, 3u);
  EXPECT_EQ(j.counts().corrupt, 0u);
  // The line format: hash, space, the record.
  const std::string first = Slurp(path_).substr(0, Slurp(path_).find('\n') + 1);
  EXPECT_EQ(first, Journal::RecordLine("a", "fp1", {{"rows", {"1,2"}}}));
  EXPECT_EQ(first.substr(0, 16), ContentHash(first.substr(17, first.size() - 18)));
}

TEST_F(JournalTest, DamagedAndForeignRecordsAreDropped) {
  {
    Journal j(path_, "fp1");
    j.Append("keep", 1);
    j.Append("edited", 2);
    j.Append("cut", 3);
  }
  std::string text = Slurp(path_);
  // Edit the value of the second record without fixing its hash, cut the last line short.
  const size_t second = text.find("\"edited\"");
  const size_t value = text.find("\"value\":2", second);
  ASSERT_NE(value, std::string::npos);
  text[value + 8] = '7';
  text.resize(text.size() - 5);
  // And a whole, well-formed record of another fingerprint, a line of rubbish, and a record cut
  // off by a kill: no final newline.
  text += "\n" + Journal::RecordLine("foreign", "fp2", 4);
  text += "not a record at all\n";
  const std::string whole = Journal::RecordLine("killed", "fp1", 6);
  text += whole.substr(0, whole.size() / 2);
  std::ofstream(path_, std::ios::binary | std::ios::trunc) << text;
  Journal j(path_, "fp1");
  EXPECT_NE(j.Find("keep"), nullptr);
  EXPECT_EQ(j.Find("edited"), nullptr);
  EXPECT_EQ(j.Find("cut"), nullptr);
  EXPECT_EQ(j.Find("foreign"), nullptr);
  EXPECT_EQ(j.counts().loaded, 1u);
  EXPECT_EQ(j.Find("killed"), nullptr);
  EXPECT_EQ(j.counts().corrupt, 4u);
  EXPECT_EQ(j.counts().mismatch, 1u);
  // Appending after the cut-off line: the journal ends that line first, so the new record is whole.
  j.Append("after", 5);
  Journal again(path_, "fp1");
  EXPECT_NE(again.Find("after"), nullptr);
  EXPECT_EQ(again.counts().loaded, 2u);
}

TEST_F(JournalTest, CompactKeepsTheNamedRecordsInOrderAndImportAddsOthers) {
  const std::string other = (dir_ / "other.jsonl").string();
  { Journal o(other, "fp1"); o.Append("x", "from the other"); }
  Journal j(path_, "fp1");
  j.Append("b", 2);
  j.Append("a", 1);
  j.Append("dropped", 0);
  j.Import(other);
  j.Import((dir_ / "missing.jsonl").string());
  j.Compact({"a", "x", "b", "never"});
  EXPECT_EQ(Slurp(path_), Journal::RecordLine("a", "fp1", 1) + Journal::RecordLine("x", "fp1", "from the other") +
                               Journal::RecordLine("b", "fp1", 2));
  j.Append("c", 3);  // still appendable after compaction
  Journal again(path_, "fp1");
  EXPECT_EQ(again.counts().loaded, 4u);
}

}  // namespace
}  // namespace epinet
