// The output set of a study (`reproduce`, `sweep`, the demo's report) as tables: the shard a run
// belongs to, each run's rows written as CSV tables under its run id, the set's manifest.json,
// the check that an existing set is one of the command's, and `epinet merge`, which joins the
// shards of a study. The schemas of the tables are in table_schema.h.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "epinet/core/output_set.h"
#include "epinet/studies/table_schema.h"

namespace epinet {

// A run's rows, by table; each row a CSV line without the leading run id and newline.
using TableRows = std::map<std::string, std::vector<std::string>>;

// ---- shards --------------------------------------------------------------------------------
// Run i of a plan belongs to shard i mod N (0-based K of --shard K/N is K−1), so each shard
// holds every N-th run and the shards of a plan are disjoint and complete.
bool InShard(size_t run, int shard_index, int shard_count);
// The runs of [0, runs_total) in the shard, ascending.
std::vector<size_t> ShardRuns(size_t runs_total, int shard_index, int shard_count);
// Their number: ⌊total/N⌋, plus one for the first total mod N shards.
size_t ShardRunCount(size_t runs_total, int shard_index, int shard_count);

// ---- tables --------------------------------------------------------------------------------
// The CSV body of every table with rows among the runs `which` (run i's rows as "i,ROW\n", in
// the order of `which`).
std::map<std::string, std::string> TableBodies(const std::vector<TableRows>& results, const std::vector<size_t>& which);
// A table file's whole text: "run," + the schema's header, then `body`.
std::string TableFileText(const TableSchema& schema, const std::string& body);
// Writes DIR/TABLE.csv (atomically) and returns its text.
std::string WriteTableFile(const std::string& dir, const std::string& table, const TableSchema& schema,
                           const std::string& body);

// What a set's manifest.json says beyond its tables.
struct TableSetSpec {
  std::string dir;                          // where the tables and manifest.json are written
  const Schemas* schemas = nullptr;         // the schema of every table a run may write
  std::vector<std::string> fixed_tables;    // written even without rows (a sweep's runs, timing)
  size_t runs_total = 0;                    // runs of the whole plan
  int shard_index = 0, shard_count = 1;
  nlohmann::json fields = nlohmann::json::object();  // the command's own keys
};

// Writes one CSV per table of the runs `mine` (those with rows, and the fixed ones) into
// spec.dir and then manifest.json: spec.fields and version, git_commit, shard_index,
// shard_count, runs_total, runs_in_shard, tables, rows (per table), runs_with_rows, files
// ({NAME.csv: ContentHash of its text}) and schema ({TABLE: "run:int,..."}). Every file is
// written atomically. Returns the manifest.
nlohmann::json WriteTableSet(const TableSetSpec& spec, const std::vector<TableRows>& results, const std::vector<size_t>& mine);

// ---- the set on disk -----------------------------------------------------------------------
// The options of a study's output set (core/output_set.h): staged in .OUT.partial (kept across
// a kill, docs/journal.md), its sets marked by manifest.json, an existing one continued with
// `resume` or replaced with `force`; an adopted .OUT.partial keeps its journal and `also_keep`.
OutputSetOptions StudySetOptions(bool resume, bool force, const std::vector<std::string>& also_keep = {});
// The command whose set a manifest describes: "sweep" ("kind"), "demo" (its "command"),
// "reproduce" (runs_total and experiments, the manifest of reproduce and of its merge), or ""
// (none of these).
std::string SetKind(const nlohmann::json& manifest);
// Refuses to resume or replace the set in `target` (it holds manifest.json) unless it is a set
// of `kind`: --resume would take another command's rows, and the swap would delete its files.
// `shown` is the directory as the user gave it.  @throws ConfigError.
void CheckSetKind(const std::string& target, const std::string& kind, const std::string& shown, bool resume);

// ---- merge ---------------------------------------------------------------------------------
// Joins shard directories into `out`: rows of each table sorted by run id. Every shard is
// checked first: its manifest's keys and their types, the CSV headers against the program's
// schemas (a sweep's from its grid's columns), a recorded schema against them, every row's field
// count and run id (an integer of this shard, in no other shard), the row counts against the
// manifest, the runs against runs_in_shard, and the shard set complete — unless
// `allow_partial`, which merges fewer and marks the manifest "partial": true with
// "missing_shards". Shards of `epinet sweep` (manifest "kind": "sweep") must share the grid
// digest, shards of `epinet reproduce` their options. The merged manifest is the first shard's
// with the merged tables, row counts, file hashes and schemas, and no journal (the shards keep
// theirs). Returns it.
// @throws ConfigError naming the file (and line) of the first fault.
nlohmann::json MergeShards(const std::vector<std::string>& dirs, const std::string& out, bool allow_partial = false);

}  // namespace epinet
