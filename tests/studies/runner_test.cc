// The studies' runner (studies/runner.h) on a plan of cheap synthetic runs: every run of the
// shard once, a second invocation over the same directory computing nothing, and a journal record
// taken only when it verifies (checksum, fingerprint, group, schema, the command's own check).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "epinet/core/io.h"
#include "epinet/studies/runner.h"
#include "support/temp_dir.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

using test::Slurp;

const Schemas& TestSchemas() {
  static const Schemas s = {{"squares", ParseSchema("x:int,x2:int")}, {"notes", ParseSchema("note")}};
  return s;
}

class Runner : public test::TempDirTest {
 protected:
  void SetUp() override {
    test::TempDirTest::SetUp();
  }
  // Run i writes the row "i,i²" to squares; runs 0–2 form group "a", the others "b".
  std::vector<PlannedRun> Plan(size_t n = 5) {
    std::vector<PlannedRun> plan;
    for (size_t i = 0; i < n; ++i)
      plan.push_back({i < 3 ? "a" : "b", "square " + std::to_string(i), "run of " + std::to_string(i), [this, i] {
                        ++calls_;
                        return TableRows{{"squares", {std::to_string(i) + "," + std::to_string(i * i)}}};
                      }});
    return plan;
  }
  RunnerOptions Options(const std::string& fingerprint = "build 1") {
    RunnerOptions o;
    o.dir = dir_.string();
    o.fingerprint = fingerprint;
    o.schemas = &TestSchemas();
    o.pool = {"test", 2, false};
    return o;
  }
  std::string JournalPath() const { return (dir_ / kJournalFile).string(); }
  std::atomic<int> calls_{0};
};

TEST_F(Runner, RunsEveryRunOfTheShardOnce) {
  RunnerOptions o = Options();
  o.shard_index = 1;
  o.shard_count = 2;
  const RunnerOutcome out = RunJournaled(Plan(), o);
  EXPECT_EQ(calls_, 2);
  EXPECT_EQ(out.mine, (std::vector<size_t>{1, 3}));
  EXPECT_EQ(out.results[3].at("squares"), (std::vector<std::string>{"3,9"}));
}

// Both groups write "squares", so the file left is the group that ended last: with one worker the
// runs end in run order and that is group "b" (with two, either group may end last).
TEST_F(Runner, WritesEachGroupsTablesUnderTheRunIds) {
  RunnerOptions o = Options();
  o.pool = {"test", 1, false};
  RunJournaled(Plan(), o);
  EXPECT_EQ(Slurp(dir_ / "squares.csv"), "run,x,x2\n3,3,9\n4,4,16\n");
}

TEST_F(Runner, SecondInvocationTakesEveryRunFromTheJournal) {
  RunJournaled(Plan(), Options());
  calls_ = 0;
  const RunnerOutcome again = RunJournaled(Plan(), Options());
  EXPECT_EQ(calls_, 0);
  EXPECT_EQ(again.resumed, 5u);
  EXPECT_EQ(again.results[4].at("squares"), (std::vector<std::string>{"4,16"}));
}

// Whatever the journal held before (here a record of a run of another plan) and whatever order
// the runs ended in, it ends with the records of the shard's runs alone, in run order.
TEST_F(Runner, JournalEndsWithTheShardsRecordsInRunOrder) {
  WriteFileAtomic(JournalPath(), Journal::RecordLine("square 99", "build 1", RunRecord("b", {{"squares", {"99,9801"}}})));
  RunJournaled(Plan(), Options());
  std::string want;
  for (size_t i = 0; i < 5; ++i)
    want += Journal::RecordLine("square " + std::to_string(i), "build 1",
                                RunRecord(i < 3 ? "a" : "b", {{"squares", {std::to_string(i) + "," + std::to_string(i * i)}}}));
  EXPECT_EQ(Slurp(JournalPath()), want);
}

TEST_F(Runner, RecordWithABadChecksumIsComputedAgain) {
  RunJournaled(Plan(), Options());
  std::string text = Slurp(JournalPath());
  text[text.find("\"0,0\"") + 1] ^= 1;  // the first record's row, "0,0" → "1,0"
  WriteFileAtomic(JournalPath(), text);
  calls_ = 0;
  const RunnerOutcome out = RunJournaled(Plan(), Options());
  EXPECT_EQ(calls_, 1);
  EXPECT_EQ(out.journal.corrupt, 1u);
}

TEST_F(Runner, RecordOfAnotherFingerprintIsComputedAgain) {
  RunJournaled(Plan(), Options("build 1"));
  calls_ = 0;
  const RunnerOutcome out = RunJournaled(Plan(), Options("build 2"));
  EXPECT_EQ(calls_, 5);
  EXPECT_EQ(out.journal.mismatch, 5u);
}

// A record whose checksum and fingerprint hold but whose rows are not rows of the table (here an
// int column holding text) is not taken: the run is computed again and counted refused.
TEST_F(Runner, RecordWhoseRowDoesNotFitTheSchemaIsComputedAgain) {
  WriteFileAtomic(JournalPath(), Journal::RecordLine("square 2", "build 1", RunRecord("a", {{"squares", {"2,four"}}})));
  const RunnerOutcome out = RunJournaled(Plan(), Options());
  EXPECT_EQ(calls_, 5);
  EXPECT_EQ(out.refused, 1u);
  EXPECT_EQ(out.results[2].at("squares"), (std::vector<std::string>{"2,4"}));
}

TEST_F(Runner, RecordOfATableWithoutSchemaIsComputedAgain) {
  WriteFileAtomic(JournalPath(), Journal::RecordLine("square 2", "build 1", RunRecord("a", {{"cubes", {"2,8"}}})));
  EXPECT_EQ(RunJournaled(Plan(), Options()).refused, 1u);
}

TEST_F(Runner, RecordOfAnotherGroupIsComputedAgain) {
  WriteFileAtomic(JournalPath(), Journal::RecordLine("square 2", "build 1", RunRecord("b", {{"squares", {"2,4"}}})));
  EXPECT_EQ(RunJournaled(Plan(), Options()).refused, 1u);
}

TEST_F(Runner, RecordWithAGroupThatIsNoNameIsComputedAgain) {
  nlohmann::json record = RunRecord("a", {{"squares", {"2,4"}}});
  record["experiment"] = 7;
  WriteFileAtomic(JournalPath(), Journal::RecordLine("square 2", "build 1", record));
  EXPECT_EQ(RunJournaled(Plan(), Options()).refused, 1u);
}

TEST_F(Runner, RecordTheCommandDoesNotAdoptIsComputedAgain) {
  RunJournaled(Plan(), Options());
  calls_ = 0;
  RunnerOptions o = Options();
  o.adopt = [](size_t i, const TableRows&) { return i != 4; };
  const RunnerOutcome out = RunJournaled(Plan(), o);
  EXPECT_EQ(calls_, 1);
  EXPECT_EQ(out.refused, 1u);
}

TEST_F(Runner, ImportedJournalsRecordsAreTaken) {
  const fs::path other = dir_ / "finished";
  fs::create_directories(other);
  WriteFileAtomic((other / kJournalFile).string(),
                  Journal::RecordLine("square 1", "build 1", RunRecord("a", {{"squares", {"1,1"}}})));
  RunnerOptions o = Options();
  o.imports = {(other / kJournalFile).string()};
  EXPECT_EQ(RunJournaled(Plan(), o).resumed, 1u);
}

TEST_F(Runner, RunWritingARowOfAnotherShapeFails) {
  std::vector<PlannedRun> plan = Plan(2);
  plan[1].run = [] { return TableRows{{"squares", {"1,1,1"}}}; };
  try {
    RunJournaled(plan, Options());
    ADD_FAILURE() << "took a row of three fields for a table of two";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("run 1 (run of 1): the run wrote a row of table squares: 3 fields"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(Runner, FailedRunLeavesTheOthersJournaled) {
  std::vector<PlannedRun> plan = Plan(3);
  plan[1].run = []() -> TableRows { throw std::runtime_error("no convergence"); };
  EXPECT_THROW(RunJournaled(plan, Options()), std::runtime_error);
  Journal j(JournalPath(), "build 1");
  EXPECT_NE(j.Find("square 0"), nullptr);
  EXPECT_NE(j.Find("square 2"), nullptr);
}

TEST_F(Runner, FailedRunIsNamedWithTheWayToResume) {
  std::vector<PlannedRun> plan = Plan(2);
  plan[0].run = []() -> TableRows { throw std::runtime_error("no convergence"); };
  try {
    RunJournaled(plan, Options());
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "run 0 (run of 0): no convergence (finished runs are kept: rerun with --resume)");
  }
}

TEST(RunRecord, RoundTripsThroughFromRecord) {
  const TableRows rows = {{"squares", {"3,9"}}, {"notes", {"fine", ""}}};
  TableRows back;
  ASSERT_TRUE(FromRecord(RunRecord("a", rows), "a", TestSchemas(), back));
  EXPECT_EQ(back, rows);
}

}  // namespace
}  // namespace epinet
