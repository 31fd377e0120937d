// The tables the studies write, with their schemas, in one place: every CSV of `reproduce`,
// `sweep` and the demo's report is the column `run` (the run id) followed by the columns of its
// table's schema, and each set's manifest.json records the schema of each of its tables
// ("schema": {TABLE: "run:int,plant:text,..."}), which the report scripts read instead of
// knowing the columns themselves (docs/journal.md, "The manifest").
//
// A column's type says how its cells are written and read: int (a decimal integer), real (a
// number as CsvNumber writes it, nan and ±inf included), flag (0 or 1), text (anything without a
// comma, a quote or a line break).
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace epinet {

enum class ColumnType { kInt, kReal, kFlag, kText };
const char* ToString(ColumnType t);  // "int", "real", "flag", "text"

struct Column {
  std::string name;
  ColumnType type = ColumnType::kText;
};

// The columns of a table after the leading run id.
struct TableSchema {
  std::vector<Column> columns;

  // "plant,backend,seed": the CSV header without "run,".
  std::string Header() const;
  // "run:int,plant:text,backend:text,seed:int": the whole header with types, as manifest.json
  // records it.
  std::string Text() const;
  // "" when `row` (a CSV line without the run id) has one field per column, each of its
  // column's type; else what is wrong ("7 fields, the table has 8 columns", "column n: \"x\" is
  // not an integer").
  std::string CheckRow(std::string_view row) const;
  // The row of `cells` (column → cell text) in column order.
  // @throws std::logic_error naming a column without a cell.
  std::string Row(const std::map<std::string, std::string>& cells) const;
  // The position of column `name` after the run id.  @throws std::logic_error if absent.
  size_t Index(const std::string& name) const;
};

// "plant,seed:int,W_rel_err:real": columns, each NAME or NAME:TYPE (text when untyped).
// @throws std::invalid_argument for an empty name or an unknown type.
TableSchema ParseSchema(std::string_view spec);

using Schemas = std::map<std::string, TableSchema>;

// The tables of `epinet reproduce` (and of the demo's report, which writes the convergence
// experiment's): one per table name.
const Schemas& ReproduceSchemas();

// A sweep's runs.csv: the grid's axis columns (text, as SweepCell writes them), then replicate,
// seed, status, iterations, W_rel_err, J_ratio, task_success, samples, p, T, regression_bytes.
// An axis on one of these keys (seed, T) is that column, in the axes' place and of its type.
TableSchema SweepRunsSchema(const std::vector<std::string>& axes);
// A sweep's timing.csv: wall_s, learn_s, s_per_iteration, peak_rss_kb.
TableSchema SweepTimingSchema();
// Both, under "runs" and "timing".
Schemas SweepSchemas(const std::vector<std::string>& axes);

// {TABLE: schema.Text()} of `tables` (each must be in `schemas`): a manifest's "schema".
// @throws std::out_of_range for a table without a schema.
nlohmann::json SchemaJson(const Schemas& schemas, const std::vector<std::string>& tables);

}  // namespace epinet
