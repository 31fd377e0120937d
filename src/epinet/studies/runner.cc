#include "epinet/studies/runner.h"

#include <chrono>
#include <map>
#include <mutex>
#include <stdexcept>

namespace epinet {
namespace {

// "" when every table of `rows` has a schema and every row fits it; else what does not.
std::string CheckRows(const TableRows& rows, const Schemas& schemas) {
  for (const auto& [table, r] : rows) {
    const auto s = schemas.find(table);
    if (s == schemas.end()) return "table " + table + " has no schema";
    for (const std::string& row : r)
      if (const std::string why = s->second.CheckRow(row); !why.empty()) return "a row of table " + table + ": " + why;
  }
  return "";
}

}  // namespace

nlohmann::json RunRecord(const std::string& group, const TableRows& rows) {
  nlohmann::json tables = nlohmann::json::object();
  for (const auto& [table, r] : rows) tables[table] = r;
  return {{"experiment", group}, {"tables", tables}};
}

bool FromRecord(const nlohmann::json& v, const std::string& group, const Schemas& schemas, TableRows& out) {
  if (!v.is_object() || !v.contains("experiment") || v["experiment"] != group || !v.contains("tables") ||
      !v["tables"].is_object())
    return false;
  TableRows t;
  for (const auto& [table, rows] : v["tables"].items()) {
    if (!rows.is_array()) return false;
    std::vector<std::string>& dst = t[table];
    for (const auto& r : rows) {
      if (!r.is_string()) return false;
      dst.push_back(r.get<std::string>());
    }
  }
  if (!CheckRows(t, schemas).empty()) return false;
  out = std::move(t);
  return true;
}

RunnerOutcome RunJournaled(const std::vector<PlannedRun>& plan, const RunnerOptions& o) {
  RunnerOutcome out;
  out.mine = ShardRuns(plan.size(), o.shard_index, o.shard_count);
  out.results.resize(plan.size());
  Journal journal(o.dir + "/" + kJournalFile, o.fingerprint);
  for (const std::string& other : o.imports) journal.Import(other);
  std::vector<size_t> todo;
  std::map<std::string, size_t> remaining;                 // group → runs of the shard not yet finished
  std::map<std::string, std::vector<size_t>> runs_of;      // group → the shard's runs
  for (size_t i : out.mine) {
    runs_of[plan[i].group].push_back(i);
    if (const nlohmann::json* rec = journal.Find(plan[i].key)) {
      TableRows rows;
      if (FromRecord(*rec, plan[i].group, *o.schemas, rows) && (!o.adopt || o.adopt(i, rows))) {
        out.results[i] = std::move(rows);
        ++out.resumed;
        continue;
      }
      ++out.refused;
    }
    todo.push_back(i);
    ++remaining[plan[i].group];
  }
  out.journal = journal.counts();
  if (o.on_resume) o.on_resume(out);

  // A group's tables are written into DIR as soon as its last run ends (at once if none is left).
  std::mutex write_mutex;
  auto write_group = [&](const std::string& g) {
    for (const auto& [table, body] : TableBodies(out.results, runs_of[g]))
      WriteTableFile(o.dir, table, o.schemas->at(table), body);
  };
  for (const auto& [g, runs] : runs_of)
    if (!remaining.count(g)) write_group(g);

  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<std::string> errors = RunPool(todo.size(), o.pool, [&](size_t k) {
    const size_t i = todo[k];
    TableRows rows = plan[i].run();
    if (const std::string why = CheckRows(rows, *o.schemas); !why.empty())
      throw std::logic_error("the run wrote " + why);
    journal.Append(plan[i].key, RunRecord(plan[i].group, rows));
    out.results[i] = std::move(rows);
    std::lock_guard<std::mutex> lock(write_mutex);
    if (--remaining[plan[i].group] == 0) write_group(plan[i].group);
    return plan[i].label;
  });
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (size_t k = 0; k < todo.size(); ++k)
    if (!errors[k].empty())
      throw std::runtime_error("run " + std::to_string(todo[k]) + " (" + plan[todo[k]].label + "): " + errors[k] +
                               " (finished runs are kept: rerun with --resume)");

  std::vector<std::string> keys;
  for (size_t i : out.mine) keys.push_back(plan[i].key);
  journal.Compact(keys);  // the finished set's journal: its runs in run order
  return out;
}

}  // namespace epinet
