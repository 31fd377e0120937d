// The tables' schemas (studies/table_schema.h): the header and the typed text a manifest
// records, the row check of every column type, rows built by column name, the sweep's columns,
// and the report fixture's schemas equal to the program's.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "epinet/studies/table_schema.h"

namespace epinet {
namespace {

const TableSchema& Sample() {
  static const TableSchema s = ParseSchema("plant,n:int,W_rel_err:real,ok:flag");
  return s;
}

TEST(TableSchema, HeaderIsTheColumnNames) { EXPECT_EQ(Sample().Header(), "plant,n,W_rel_err,ok"); }

TEST(TableSchema, TextTypesEveryColumnAfterTheRunId) {
  EXPECT_EQ(Sample().Text(), "run:int,plant:text,n:int,W_rel_err:real,ok:flag");
}

TEST(TableSchema, UnknownTypeIsRefused) { EXPECT_THROW(ParseSchema("n:integer"), std::invalid_argument); }

TEST(TableSchema, EmptyColumnNameIsRefused) { EXPECT_THROW(ParseSchema("plant,,n:int"), std::invalid_argument); }

struct RowCase {
  const char* name;
  const char* row;
  const char* error;  // "" = the row fits; else a part of the message
};

class CheckRow : public ::testing::TestWithParam<RowCase> {};

TEST_P(CheckRow, SaysWhatDoesNotFit) {
  const std::string why = Sample().CheckRow(GetParam().row);
  if (std::string(GetParam().error).empty()) {
    EXPECT_EQ(why, "") << GetParam().row;
  } else {
    EXPECT_NE(why.find(GetParam().error), std::string::npos) << GetParam().row << " → " << why;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cells, CheckRow,
    ::testing::Values(RowCase{"Fits", "cartpole,4,1e-08,1", ""}, RowCase{"NegativeIntAndNan", "cartpole,-4,nan,0", ""},
                      RowCase{"MinusInf", "cartpole,4,-inf,0", ""}, RowCase{"EmptyText", ",4,0.5,0", ""},
                      RowCase{"TooFewFields", "cartpole,4,1e-08", "3 fields, the table has 4 columns"},
                      RowCase{"TooManyFields", "cartpole,4,1e-08,1,x", "5 fields, the table has 4 columns"},
                      RowCase{"DecimalInt", "cartpole,4.5,1e-08,1", "column n: \"4.5\" is not an integer"},
                      RowCase{"EmptyInt", "cartpole,,1e-08,1", "column n: \"\" is not an integer"},
                      RowCase{"WordForReal", "cartpole,4,fast,1", "column W_rel_err: \"fast\" is not a number"},
                      RowCase{"FlagTwo", "cartpole,4,1e-08,2", "column ok: \"2\" is not 0 or 1"},
                      RowCase{"QuoteInText", "cart\"pole,4,1e-08,1", "column plant"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(TableSchema, RowPutsTheCellsInColumnOrder) {
  EXPECT_EQ(Sample().Row({{"ok", "1"}, {"W_rel_err", "0.5"}, {"plant", "pointmass"}, {"n", "4"}}), "pointmass,4,0.5,1");
}

TEST(TableSchema, RowWithoutACellIsAProgrammingError) {
  EXPECT_THROW(Sample().Row({{"plant", "pointmass"}, {"n", "4"}, {"ok", "1"}}), std::logic_error);
}

TEST(TableSchema, IndexCountsAfterTheRunId) { EXPECT_EQ(Sample().Index("W_rel_err"), 2u); }

TEST(SweepRunsSchema, WithoutSeedOrTAxesHasEveryColumn) {
  EXPECT_EQ(SweepRunsSchema({"n", "sigma2"}).Header(),
            "n,sigma2,replicate,seed,status,iterations,W_rel_err,J_ratio,task_success,samples,p,T,regression_bytes");
}

TEST(SweepRunsSchema, AxisColumnsAreText) { EXPECT_EQ(SweepRunsSchema({"n"}).columns[0].type, ColumnType::kText); }

TEST(SweepRunsSchema, SeedAndTAxesTakeTheirColumnsPlace) {
  const TableSchema s = SweepRunsSchema({"T", "seed"});
  EXPECT_EQ(s.Header(), "T,seed,replicate,status,iterations,W_rel_err,J_ratio,task_success,samples,p,regression_bytes");
  EXPECT_EQ(s.columns[1].type, ColumnType::kInt);
}

TEST(SweepTimingSchema, IsFourRealColumns) {
  EXPECT_EQ(SweepTimingSchema().Text(), "run:int,wall_s:real,learn_s:real,s_per_iteration:real,peak_rss_kb:real");
}

TEST(SchemaJson, TableWithoutSchemaIsRefused) { EXPECT_THROW(SchemaJson(ReproduceSchemas(), {"nosuch"}), std::out_of_range); }

// The report's tests build their fixture from tests/report/schema.json: it must be the program's.
TEST(ReproduceSchemas, AreTheReportFixturesSchemas) {
  std::ifstream in(std::string(EPINET_SOURCE_DIR) + "/tests/report/schema.json");
  ASSERT_TRUE(in) << "tests/report/schema.json";
  std::stringstream text;
  text << in.rdbuf();
  std::vector<std::string> tables;
  for (const auto& [name, schema] : ReproduceSchemas()) tables.push_back(name);
  EXPECT_EQ(nlohmann::json::parse(text.str()), SchemaJson(ReproduceSchemas(), tables));
}

}  // namespace
}  // namespace epinet
