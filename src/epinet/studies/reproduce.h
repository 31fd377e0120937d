// `epinet reproduce`: every experiment of the paper's results section (and beyond), on the
// linear model and, where built, on MuJoCo, as tidy CSV tables. Runs are independent, seeded
// from their own settings, executed on a pool of threads and written in run order, so the
// tables are identical whatever the number of jobs; --shard K/N runs every N-th run and
// `epinet merge` joins shards (output_tables.h). Plots and report.md are made from the CSVs alone
// (scripts/report.py).
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "epinet/core/journal.h"
#include "epinet/core/kinds.h"
#include "epinet/setup/settings.h"
#include "epinet/studies/output_tables.h"

namespace epinet {

class PlantBackend;
struct LearnReport;

struct ReproduceOptions {
  std::string out = "runs/reproduce";
  bool quick = false;
  int jobs = 0;                      // 0 = hardware concurrency
  std::vector<std::string> only;     // experiment names; empty = all
  int shard_index = 0, shard_count = 1;  // run i belongs to shard (i mod count)
  std::vector<BackendKind> backends = {BackendKind::kLinear};
  bool progress = true;
  // Journals of earlier runs whose records may be reused besides out/journal.jsonl (resuming
  // over a finished set: its journal). Records are checked (docs/journal.md).
  std::vector<std::string> journal_imports;
};

struct ReproduceStats {
  int runs = 0;         // runs of this shard
  int resumed = 0;      // of them, taken from the journal instead of computed
  Journal::Counts journal;  // records read: accepted, corrupt, of another build
};

struct ExperimentRun {
  std::string experiment;
  std::string key;  // the run's journal key: its experiment and parameters, unique in a plan
  std::function<TableRows()> run;
};

// Names of all experiments, in report order. The schemas of their tables: ReproduceSchemas()
// (table_schema.h).
const std::vector<std::string>& ExperimentNames();

// The run list of the selected experiments.  @throws ConfigError for an unknown name.
std::vector<ExperimentRun> PlanRuns(const ReproduceOptions& opt);

// Executes this shard's runs on the studies' runner (runner.h) and writes one CSV per table into
// opt.out (atomically), plus manifest.json and journal.jsonl. Each finished run is appended to
// opt.out/journal.jsonl at once and each experiment's tables are written as soon as its last run
// ends; runs whose record is found in that journal (or in opt.journal_imports) and verifies are
// not computed again, so the tables are the same bytes whether or not the run was interrupted.
ReproduceStats RunReproduce(const ReproduceOptions& opt);

// The fingerprint of this build's reproduce journal records (version and git commit).
std::string ReproduceJournalFingerprint();

// The convergence experiment's rows of one finished learner run (`backend` is the one it ran
// on): "convergence", and with `detail` "heatmap", "w_elements", "activity" and
// "trajectories" (the learned and the optimal policy's task checks). `epinet demo` reports its
// runs with them.
TableRows ConvergenceTables(const LearnReport& rep, const PlantBackend& backend, bool detail);

// The settings of a run that differ from the paper's for its plant (the same plant and seed on
// the linear model, the paper's settings), among the keys a claim rests on: W0, tol,
// theta0_max, solver, T, sigma2, gamma, dt, strategy, max_iter, n. A JSON object key → the
// run's value (config.json's form); empty when the run used the paper's settings.
nlohmann::json PaperDepartures(const Settings& run);

// Writes one CSV per table (run i's rows under run id i, for i in `mine`) and manifest.json into
// opt.out, each atomically (WriteTableSet with reproduce's keys: quick, backends, experiments,
// mujoco_warnings, wall_s and, with runs_resumed ≥ 0, runs_resumed and journal): what
// RunReproduce writes at its end.
void WriteTables(const ReproduceOptions& opt, const std::vector<std::string>& experiments,
                 const std::vector<TableRows>& results, const std::vector<size_t>& mine, size_t runs_total,
                 double wall_s, long mujoco_warnings, long runs_resumed = -1);

// Runs scripts/report.py on `dir` (figures, report.md, report.html). Returns "" on success
// (the script's warnings, such as figures left out for want of matplotlib, go to stderr), else
// one line saying why there is no report (no Python, no script, the script's own error).
std::string MakeReport(const std::string& dir);

}  // namespace epinet
