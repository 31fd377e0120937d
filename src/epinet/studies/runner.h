// The one runner of the studies (`reproduce`, `sweep`): a plan of independent runs, each named
// by a journal key, of which this shard's are run on the pool (run_pool.h). Every finished run
// is appended to DIR/journal.jsonl at once (core/journal.h), so a study killed at any instant
// and started again over the same DIR takes the runs its journal holds instead of computing
// them; the tables are then the same bytes as those of an uninterrupted run (docs/journal.md).
//
// A run's journal record is {"experiment": GROUP, "tables": {TABLE: [ROW, ...]}}, each row a CSV
// line without the run id. A record is taken only if it verifies: its line's checksum and
// fingerprint (the journal's own checks), its group, every table one of the plan's schemas and
// every row a row of that table (the field count, each field of its column's type), and the
// command's own check (`adopt`). Anything else is computed again.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "epinet/core/journal.h"
#include "epinet/studies/output_tables.h"
#include "epinet/studies/run_pool.h"
#include "epinet/studies/table_schema.h"

namespace epinet {

// The journal's file name inside the set.
inline constexpr const char* kJournalFile = "journal.jsonl";

struct PlannedRun {
  std::string group;   // reproduce: the experiment; sweep: "sweep"
  std::string key;     // the journal key: the run's content, unique in a plan
  std::string label;   // names the run in progress lines and errors
  std::function<TableRows()> run;
};

struct RunnerOutcome {
  std::vector<size_t> mine;         // this shard's runs, ascending
  std::vector<TableRows> results;   // by run index (empty for the runs of other shards)
  size_t resumed = 0;               // runs taken from the journal
  size_t refused = 0;               // runs whose record was found but did not verify
  Journal::Counts journal;          // lines read: accepted, corrupt, of another fingerprint
  double wall_s = 0;                // compute time of the runs of this invocation
};

struct RunnerOptions {
  std::string dir;                     // DIR: the journal, and each group's tables once its runs end
  std::string fingerprint;             // of this build and of what all the records share
  std::vector<std::string> imports;    // further journals whose records may be taken (a finished set's)
  const Schemas* schemas = nullptr;    // every table a run writes
  int shard_index = 0, shard_count = 1;
  PoolOptions pool;
  // Whether the verified record of run i may be taken (a sweep's: one row per table and, with
  // --keep-runs, its run directory, which it may bring along). Unset: every verified record.
  std::function<bool(size_t, const TableRows&)> adopt;
  // Called with the outcome so far (mine, resumed, refused, journal) once the records are read,
  // before any run starts (a sweep's --resume line).
  std::function<void(const RunnerOutcome&)> on_resume;
};

// The journal record of a run's rows, and back: false when `record` is not a record of `group`
// with rows of the tables of `schemas` (then `out` is untouched).
nlohmann::json RunRecord(const std::string& group, const TableRows& rows);
bool FromRecord(const nlohmann::json& record, const std::string& group, const Schemas& schemas, TableRows& out);

// Runs this shard's runs of `plan` that the journal does not hold, journaling each at once;
// writes each group's tables into DIR as soon as the group's last run of the shard ended; at the
// end rewrites the journal with the records of the shard's runs alone, in run order. A run that
// writes a table without a schema, or a row that is not one of its table, fails (a programming
// error, caught before it reaches the journal).
// @throws std::runtime_error naming the first run that failed, after every other run has ended
//   (their records are kept: the run can be resumed).
RunnerOutcome RunJournaled(const std::vector<PlannedRun>& plan, const RunnerOptions& options);

}  // namespace epinet
