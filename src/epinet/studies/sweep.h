// `epinet sweep`: a grid over any keys of a learn config (docs/sweeps.md). A grid file holds a
// base config (the keys of `epinet learn --config`, as strict) and a list of axes; every point
// of the product of the axes is a learn config, run `seeds` times with seeds derived from the
// grid's seed and the point alone, by the learn job (RunLearn), on the runner reproduce uses
// (runner.h): each finished run's rows are journaled at once, so a killed sweep restarted over
// the same staging directory redoes only what was missing; the tables (runs.csv, timing.csv,
// their schemas in table_schema.h), journal.jsonl and manifest.json are written at the end, and
// the caller adds summary.csv and commits the whole as one output set. Shards (run i belongs to
// shard i mod N, output_tables.h) are joined by MergeShards.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "epinet/setup/settings.h"

namespace epinet {

// One run of a grid: a point (the axis values) and a replicate.
struct SweepRun {
  size_t id = 0;               // index in the whole expansion (the CSVs' "run" column)
  size_t point = 0;            // index of the point
  int replicate = 0;           // 0 … seeds−1
  nlohmann::json values;       // column → the axis value of this point
  nlohmann::json config;       // the learn config of this run (base + values + seed [+ T])
  Settings settings;           // config resolved as `epinet learn --config` resolves it
};

struct SweepPlan {
  nlohmann::json grid;               // the grid as read (written to grid.json and the manifest)
  std::string digest;                // of the canonical grid text: shards and journal records must agree
  std::vector<std::string> columns;  // axis keys in column order (zipped keys in key order)
  int seeds = 1;
  std::uint64_t seed = 1;            // the grid's seed
  std::vector<SweepRun> runs;
};

// Expands and checks a grid: every run's config is resolved before anything runs, so a bad
// value anywhere is a ConfigError naming `where` (the file), the axis or point, and the key.
SweepPlan PlanSweep(const nlohmann::json& grid, const std::string& where);
// Reads FILE (strict JSON) and plans it.  @throws ConfigError.
SweepPlan PlanSweepFile(const std::string& path);

// The seed of replicate r of a point: from the grid's seed, the point's axis values and r only
// (not from its position, the shard or the order of the runs).
std::uint64_t SweepSeed(std::uint64_t grid_seed, const nlohmann::json& values, int replicate);

// A value as a CSV cell: numbers and strings as they are, true/false, arrays joined by ';'.
std::string SweepCell(const nlohmann::json& v);

// The fingerprint of a sweep's journal records: this build (version, git commit) and the grid's
// digest, so that a record of another grid or build is not taken.
std::string SweepJournalFingerprint(const SweepPlan& plan);

struct SweepOptions {
  std::string out;          // the committed output directory (a finished set there, with resume)
  std::string staging;      // where to write the set (OutputSet::staging()); its journal is reused
  int jobs = 0;
  int shard_index = 0, shard_count = 1;
  bool resume = false;      // also take the runs of the finished set in `out` (same grid, build, shard)
  bool keep_runs = false;   // each run's learn output under runs/ID/
  bool isolate = false;     // each run in its own `epinet learn` process (its peak RSS measured)
  bool progress = true;
};

struct SweepOutcome {
  size_t runs = 0;          // runs of this shard
  size_t resumed = 0;       // of them taken from the journal
  size_t rejected = 0;      // journal lines not taken (damaged, another grid or build, incomplete)
  size_t failed = 0;        // status other than converged
  double wall_s = 0.0;
};

// Runs this shard's runs that staging/journal.jsonl (and, with `resume`, the finished set in
// `out`) does not hold, and writes runs.csv, timing.csv, grid.json, journal.jsonl and
// manifest.json (and runs/ with keep_runs) into options.staging.
// @throws std::runtime_error naming the first run that failed (the others stay journaled).
SweepOutcome RunSweep(const SweepPlan& plan, const SweepOptions& options);

// summary.csv of a complete sweep directory (runs.csv + manifest.json): one row per point,
// counts of converged / failed runs and median, min, max over the converged runs only.
void WriteSweepSummary(const std::string& dir);

// Runs scripts/plot_sweep.py on `dir` (a figure per axis). "" on success, else why not.
std::string MakeSweepFigures(const std::string& dir);

// The number of runs and an estimate of their cost (T·p² per iteration), for --dry-run.
std::string SweepDryRun(const SweepPlan& plan, int shard_index, int shard_count, int jobs);

// --slurm: a job array (one task per shard, at most `throttle` at once, 0 = no limit) and a
// merge job after it, written into DIR/slurm/ (built in `staging`).
struct SlurmOptions {
  std::string out;          // DIR (absolute): shards in DIR/shards/K, merged into DIR/merged
  std::string staging;      // where DIR/slurm's files are built
  std::string grid_text;    // copied to DIR/slurm/grid.json
  std::string epinet;       // the absolute path of this program
  int shards = 1, throttle = 0, cpus = 1;
  std::string partition, time = "01:00:00", mem = "2G";
  bool keep_runs = false, isolate = false;
};
void WriteSlurmScripts(const SlurmOptions& o);
// Quotes a word for bash ('…' with embedded quotes escaped).
std::string ShellQuote(const std::string& s);

}  // namespace epinet
