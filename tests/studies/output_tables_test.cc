// A study's output tables (studies/output_tables.h): the shard filter, tables written under run
// ids, the manifest of a set, the kind of an existing set, and merge on small synthetic shards.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "epinet/core/error.h"
#include "epinet/core/hash.h"
#include "epinet/core/io.h"
#include "epinet/studies/output_tables.h"
#include "support/temp_dir.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

using test::Slurp;

// ---- shards ----------------------------------------------------------------------------------

struct ShardCase {
  size_t run;
  int index, count;
  bool in;
};
class InShardTable : public ::testing::TestWithParam<ShardCase> {};

TEST_P(InShardTable, RunBelongsToShardRunModCount) {
  EXPECT_EQ(InShard(GetParam().run, GetParam().index, GetParam().count), GetParam().in);
}

INSTANTIATE_TEST_SUITE_P(Runs, InShardTable,
                         ::testing::Values(ShardCase{0, 0, 1, true}, ShardCase{7, 0, 1, true}, ShardCase{7, 1, 3, true},
                                           ShardCase{7, 0, 3, false}, ShardCase{2, 2, 3, true},
                                           ShardCase{3, 2, 3, false}, ShardCase{1, 0, 4, false}),
                         [](const auto& info) {
                           const ShardCase& c = info.param;
                           return "Run" + std::to_string(c.run) + "Shard" + std::to_string(c.index + 1) + "Of" +
                                  std::to_string(c.count);
                         });

TEST(ShardRuns, AreEveryNthRunFromTheIndex) { EXPECT_EQ(ShardRuns(10, 1, 3), (std::vector<size_t>{1, 4, 7})); }

TEST(ShardRuns, ShardsOfAPlanAreDisjointAndComplete) {
  for (int count = 1; count <= 5; ++count) {
    std::multiset<size_t> all;
    for (int k = 0; k < count; ++k)
      for (size_t i : ShardRuns(13, k, count)) all.insert(i);
    EXPECT_EQ(all.size(), 13u) << count;
    for (size_t i = 0; i < 13; ++i) EXPECT_EQ(all.count(i), 1u) << "run " << i << " of " << count << " shards";
  }
}

TEST(ShardRunCount, IsTheNumberOfTheShardsRuns) {
  for (int count = 1; count <= 5; ++count)
    for (int k = 0; k < count; ++k)
      for (size_t total : {size_t{0}, size_t{1}, size_t{4}, size_t{13}})
        EXPECT_EQ(ShardRunCount(total, k, count), ShardRuns(total, k, count).size()) << k << "/" << count << " of " << total;
}

// ---- tables and manifests ------------------------------------------------------------------

const Schemas& TwoTables() {
  static const Schemas s = {{"a", ParseSchema("x:int,y")}, {"b", ParseSchema("z:real")}};
  return s;
}

TEST(TableBodies, PrefixEachRowWithItsRunId) {
  const std::vector<TableRows> results = {{{"a", {"1,p"}}}, {{"a", {"2,q", "3,r"}}, {"b", {"0.5"}}}};
  const auto bodies = TableBodies(results, {1, 0});
  EXPECT_EQ(bodies.at("a"), "1,2,q\n1,3,r\n0,1,p\n");
}

TEST(TableFileText, IsTheRunColumnTheHeaderAndTheBody) {
  EXPECT_EQ(TableFileText(TwoTables().at("a"), "0,1,p\n"), "run,x,y\n0,1,p\n");
}

class TableSet : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("epinet_output_tables_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Shard k of 2 of a plan of 4 runs; run i writes a row "i,t" to table a and, for odd i, one to b.
  json Shard(int k, const std::string& name) {
    std::vector<TableRows> results(4);
    for (size_t i = 0; i < 4; ++i) {
      results[i]["a"] = {std::to_string(i) + ",t"};
      if (i % 2) results[i]["b"] = {"0.5"};
    }
    TableSetSpec spec;
    spec.dir = (dir_ / name).string();
    spec.schemas = &TwoTables();
    spec.runs_total = 4;
    spec.shard_index = k;
    spec.shard_count = 2;
    spec.fields = {{"kind", "sweep"}, {"grid_digest", "g"}, {"columns", json::array()}, {"headers", json::object()}};
    return WriteTableSet(spec, results, ShardRuns(4, k, 2));
  }
  fs::path dir_;
};

TEST_F(TableSet, WritesEachTableWithRows) {
  Shard(0, "s");
  EXPECT_EQ(Slurp(dir_ / "s/a.csv"), "run,x,y\n0,0,t\n2,2,t\n");
  EXPECT_FALSE(fs::exists(dir_ / "s/b.csv"));  // runs 0 and 2 have no rows in b
}

TEST_F(TableSet, ManifestCountsRowsAndHashesFiles) {
  const json m = Shard(1, "s");
  EXPECT_EQ(m["rows"], json({{"a", 2}, {"b", 2}}));
  EXPECT_EQ(m["files"]["b.csv"], ContentHash(Slurp(dir_ / "s/b.csv")));
  EXPECT_EQ(m["runs_with_rows"], 2);
}

TEST_F(TableSet, ManifestRecordsTheSchemaOfItsTables) {
  EXPECT_EQ(Shard(0, "s")["schema"], json({{"a", "run:int,x:int,y:text"}}));
}

TEST_F(TableSet, ManifestOnDiskIsTheReturnedOne) {
  const json m = Shard(0, "s");
  EXPECT_EQ(ReadJsonFile((dir_ / "s/manifest.json").string()), m);
}

TEST_F(TableSet, FixedTableIsWrittenWithoutRows) {
  std::vector<TableRows> results(1);
  TableSetSpec spec;
  spec.dir = (dir_ / "f").string();
  spec.schemas = &TwoTables();
  spec.fixed_tables = {"b"};
  spec.runs_total = 1;
  const json m = WriteTableSet(spec, results, {0});
  EXPECT_EQ(Slurp(dir_ / "f/b.csv"), "run,z\n");
  EXPECT_EQ(m["tables"], json({"b"}));
}

// ---- existing sets -----------------------------------------------------------------------

struct KindCase {
  const char* name;
  const char* manifest;
  const char* kind;
};
class SetKindTable : public ::testing::TestWithParam<KindCase> {};

TEST_P(SetKindTable, NamesTheCommandOfTheSet) { EXPECT_EQ(SetKind(json::parse(GetParam().manifest)), GetParam().kind); }

INSTANTIATE_TEST_SUITE_P(
    Manifests, SetKindTable,
    ::testing::Values(KindCase{"Reproduce", R"({"runs_total": 4, "experiments": ["gap"]})", "reproduce"},
                      KindCase{"ReproduceNamed", R"({"kind": "reproduce", "runs_total": 4, "experiments": []})", "reproduce"},
                      KindCase{"Sweep", R"({"kind": "sweep", "runs_total": 4})", "sweep"},
                      KindCase{"Demo", R"({"command": "demo", "runs_total": 4, "experiments": ["convergence"]})", "demo"},
                      KindCase{"NoExperiments", R"({"runs_total": 4})", ""}, KindCase{"Array", R"([1, 2])", ""},
                      KindCase{"Empty", "{}", ""}),
    [](const auto& info) { return std::string(info.param.name); });

TEST_F(TableSet, CheckSetKindRefusesAnotherCommandsSet) {
  Shard(0, "s");  // a sweep's manifest
  try {
    CheckSetKind((dir_ / "s").string(), "reproduce", "runs/x", /*resume=*/true);
    ADD_FAILURE() << "accepted a sweep set as a reproduce set";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--out runs/x holds no epinet reproduce set (its manifest.json is not one); refusing to resume it");
  }
}

TEST_F(TableSet, CheckSetKindAcceptsItsOwnSet) {
  Shard(0, "s");
  EXPECT_NO_THROW(CheckSetKind((dir_ / "s").string(), "sweep", "s", false));
}

TEST(StudySetOptions, StageResumablyAndKeepTheJournal) {
  const OutputSetOptions o = StudySetOptions(true, false, {"runs"});
  EXPECT_TRUE(o.resumable && o.resume && !o.force);
  EXPECT_EQ(o.marker, "manifest.json");
  EXPECT_EQ(o.resume_keeps, (std::vector<std::string>{"journal.jsonl", "runs"}));
}


// ---- merge ---------------------------------------------------------------------------------

class Merge : public TableSet {
 protected:
  // Shard k of `count` of a reproduce plan of 5 runs, run i writing one row to threshold.
  std::string Part(int k, int count) {
    std::vector<TableRows> results(5);
    for (size_t i = 0; i < 5; ++i) results[i]["threshold"] = {"pointmass," + std::to_string(2 * i + 2) + ",36,36,0,converged,1e-12"};
    TableSetSpec spec;
    spec.dir = (dir_ / ("s" + std::to_string(k) + "of" + std::to_string(count))).string();
    spec.schemas = &ReproduceSchemas();
    spec.runs_total = 5;
    spec.shard_index = k;
    spec.shard_count = count;
    spec.fields = {{"quick", true}, {"backends", {"linear"}}, {"experiments", {"threshold"}}, {"journal", "journal.jsonl"}};
    WriteTableSet(spec, results, ShardRuns(5, k, count));
    return spec.dir;
  }
  std::string Out(const char* name) { return (dir_ / name).string(); }
};

TEST_F(Merge, JoinsTheShardsRowsInRunOrder) {
  const std::string whole = Part(0, 1);
  MergeShards({Part(1, 2), Part(0, 2)}, Out("m"));
  EXPECT_EQ(Slurp(Out("m") + "/threshold.csv"), Slurp(whole + "/threshold.csv"));
}

TEST_F(Merge, MergedManifestRecordsTheSchemaAndNoJournal) {
  const json m = MergeShards({Part(0, 2), Part(1, 2)}, Out("m"));
  EXPECT_EQ(m["schema"], SchemaJson(ReproduceSchemas(), {"threshold"}));
  EXPECT_FALSE(m.contains("journal"));
}

TEST_F(Merge, MissingShardIsRefused) {
  try {
    MergeShards({Part(0, 2)}, Out("m"));
    ADD_FAILURE() << "merged one shard of two";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("1 of 2 shards missing (shard 2)"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(Out("m")));
}

TEST_F(Merge, AllowPartialMarksTheMissingShards) {
  const json m = MergeShards({Part(0, 2)}, Out("m"), /*allow_partial=*/true);
  EXPECT_EQ(m["partial"], true);
  EXPECT_EQ(m["missing_shards"], json({2}));
}

TEST_F(Merge, RowOfAnotherShardIsRefused) {
  const std::string s1 = Part(1, 2);
  // Run 2 belongs to shard 1/2: a row of it in shard 2/2 (its field count and the row counts fixed).
  std::string csv = Slurp(s1 + "/threshold.csv");
  csv.replace(csv.find("\n1,") + 1, 1, "2");
  WriteFileAtomic(s1 + "/threshold.csv", csv);
  try {
    MergeShards({Part(0, 2), s1}, Out("m"));
    ADD_FAILURE() << "merged a row of shard 1 found in shard 2";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("run 2 does not belong to shard 2/2"), std::string::npos) << e.what();
  }
}

TEST_F(Merge, RecordedSchemaOtherThanTheProgramsIsRefused) {
  const std::string s1 = Part(1, 2);
  json m = ReadJsonFile(s1 + "/manifest.json");
  m["schema"]["threshold"] = "run:int,plant:text,n:real,p:int,T:int,T_minus_p:int,status:text,W_rel_err:real";
  WriteFileAtomic(s1 + "/manifest.json", m.dump(2));
  try {
    MergeShards({Part(0, 2), s1}, Out("m"));
    ADD_FAILURE() << "merged a shard whose schema is not the program's";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("the schema of table \"threshold\""), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace epinet
