#include "epinet/studies/output_tables.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "epinet/core/error.h"
#include "epinet/core/hash.h"
#include "epinet/core/io.h"
#include "epinet/core/strict.h"
#include "epinet/core/version.h"

namespace epinet {

using json = nlohmann::json;

bool InShard(size_t run, int shard_index, int shard_count) {
  return run % static_cast<size_t>(shard_count) == static_cast<size_t>(shard_index);
}

std::vector<size_t> ShardRuns(size_t runs_total, int shard_index, int shard_count) {
  std::vector<size_t> mine;
  for (size_t i = 0; i < runs_total; ++i)
    if (InShard(i, shard_index, shard_count)) mine.push_back(i);
  return mine;
}

size_t ShardRunCount(size_t runs_total, int shard_index, int shard_count) {
  const size_t n = static_cast<size_t>(shard_count), k = static_cast<size_t>(shard_index);
  return runs_total / n + (k < runs_total % n ? 1 : 0);
}

std::map<std::string, std::string> TableBodies(const std::vector<TableRows>& results, const std::vector<size_t>& which) {
  std::map<std::string, std::ostringstream> tables;
  for (size_t i : which)
    for (const auto& [table, rows] : results[i])
      for (const auto& row : rows) tables[table] << i << ',' << row << '\n';
  std::map<std::string, std::string> text;
  for (auto& [table, body] : tables) text[table] = body.str();
  return text;
}

std::string TableFileText(const TableSchema& schema, const std::string& body) {
  return "run," + schema.Header() + "\n" + body;
}

std::string WriteTableFile(const std::string& dir, const std::string& table, const TableSchema& schema,
                           const std::string& body) {
  const std::string text = TableFileText(schema, body);
  WriteFileAtomic(dir + "/" + table + ".csv", text);
  return text;
}

json WriteTableSet(const TableSetSpec& spec, const std::vector<TableRows>& results, const std::vector<size_t>& mine) {
  EnsureDirectory(spec.dir);
  json m = spec.fields;
  m["version"] = version();
  m["git_commit"] = git_commit();
  m["shard_index"] = spec.shard_index;
  m["shard_count"] = spec.shard_count;
  m["runs_total"] = spec.runs_total;
  m["runs_in_shard"] = mine.size();
  std::map<std::string, std::string> bodies = TableBodies(results, mine);
  for (const std::string& t : spec.fixed_tables) bodies[t];
  std::vector<std::string> written;
  json rows = json::object(), files = json::object();
  for (const auto& [table, body] : bodies) {
    const std::string text = WriteTableFile(spec.dir, table, spec.schemas->at(table), body);
    written.push_back(table);
    rows[table] = std::count(body.begin(), body.end(), '\n');
    files[table + ".csv"] = ContentHash(text);
  }
  m["tables"] = written;
  m["rows"] = rows;
  m["files"] = files;
  m["schema"] = SchemaJson(*spec.schemas, written);
  std::set<size_t> with_rows;
  for (size_t i : mine)
    for (const auto& [table, r] : results[i])
      if (!r.empty()) with_rows.insert(i);
  m["runs_with_rows"] = with_rows.size();
  WriteFileAtomic(spec.dir + "/manifest.json", m.dump(2) + "\n");
  return m;
}

OutputSetOptions StudySetOptions(bool resume, bool force, const std::vector<std::string>& also_keep) {
  OutputSetOptions so;
  so.resumable = true;
  so.resume = resume;
  so.force = force;
  so.marker = "manifest.json";
  so.resume_keeps = {"journal.jsonl"};
  so.resume_keeps.insert(so.resume_keeps.end(), also_keep.begin(), also_keep.end());
  return so;
}

std::string SetKind(const json& m) {
  if (!m.is_object()) return "";
  if (m.contains("command")) return m["command"].is_string() ? m["command"].get<std::string>() : "";
  if (m.contains("kind") && m["kind"] == "sweep") return "sweep";
  if ((!m.contains("kind") || m["kind"] == "reproduce") && m.contains("runs_total") && m.contains("experiments"))
    return "reproduce";
  return "";
}

void CheckSetKind(const std::string& target, const std::string& kind, const std::string& shown, bool resume) {
  json m;
  try {
    m = ReadJsonFile(target + "/manifest.json");
  } catch (const std::exception&) {
  }
  if (SetKind(m) != kind)
    throw ConfigError("--out " + shown + " holds no epinet " + kind + " set (its manifest.json is not one); refusing to " +
                      (resume ? "resume" : "replace") + " it");
}

namespace {

[[noreturn]] void MergeFail(const std::string& msg) { throw ConfigError(msg); }

// A shard's kind for merge: "reproduce" (no "kind" key, as reproduce writes it) or "sweep".
std::string ManifestKind(const json& m, const std::string& path) {
  if (!m.is_object()) MergeFail(path + ": not a JSON object");
  if (!m.contains("kind")) return "reproduce";
  if (!m["kind"].is_string() || (m["kind"] != "sweep" && m["kind"] != "reproduce"))
    MergeFail(path + ": key \"kind\" must be \"reproduce\" or \"sweep\", got " + m["kind"].dump());
  return m["kind"].get<std::string>();
}

// The schemas of a shard's tables as this program writes them: reproduce's, or a sweep's for the
// columns of its grid (whose headers the manifest records, and must be those).
Schemas ShardSchemas(const json& m, const std::string& path, bool sweep) {
  if (!sweep) return ReproduceSchemas();
  std::vector<std::string> columns;
  for (const auto& c : m["columns"]) {
    if (!c.is_string()) MergeFail(path + ": \"columns\" must be an array of axis names, got " + m["columns"].dump());
    columns.push_back(c.get<std::string>());
  }
  Schemas s = SweepSchemas(columns);
  for (const auto& [t, h] : m["headers"].items())
    if (!s.count(t)) MergeFail(path + ": unknown table \"" + t + "\" in \"headers\"");
    else if (s.at(t).Header() != h.get<std::string>())
      MergeFail(path + ": header of table \"" + t + "\" is " + h.dump() + ", but the grid's columns give \"" +
                s.at(t).Header() + "\"");
  return s;
}

// The fields of a manifest that merge relies on, with their types (a shard's manifest.json).
// Returns the schemas of its tables.
Schemas CheckManifestSchema(const json& m, const std::string& path) {
  const bool sweep = ManifestKind(m, path) == "sweep";
  auto need = [&](const char* key, bool ok, const char* type) {
    if (!m.contains(key)) MergeFail(path + ": missing key \"" + key + "\"");
    if (!ok) MergeFail(path + ": key \"" + key + "\" must be " + type + ", got " + m[key].dump());
  };
  if (sweep) {
    need("grid_digest", m.contains("grid_digest") && m["grid_digest"].is_string(), "a string");
    need("headers", m.contains("headers") && m["headers"].is_object(), "an object {table: header}");
    need("columns", m.contains("columns") && m["columns"].is_array(), "an array");
    for (const auto& [t, h] : m["headers"].items())
      if (!h.is_string() || h.get<std::string>().empty()) MergeFail(path + ": header of table \"" + t + "\" must be a string");
  } else {
    need("quick", m.contains("quick") && m["quick"].is_boolean(), "true or false");
    need("backends", m.contains("backends") && m["backends"].is_array(), "an array");
    need("experiments", m.contains("experiments") && m["experiments"].is_array(), "an array");
  }
  need("shard_index", m.contains("shard_index") && m["shard_index"].is_number_integer(), "an integer");
  need("shard_count", m.contains("shard_count") && m["shard_count"].is_number_integer(), "an integer");
  need("runs_total", m.contains("runs_total") && m["runs_total"].is_number_integer(), "an integer");
  need("runs_in_shard", m.contains("runs_in_shard") && m["runs_in_shard"].is_number_integer(), "an integer");
  need("tables", m.contains("tables") && m["tables"].is_array(), "an array of table names");
  need("rows", m.contains("rows") && m["rows"].is_object(), "an object {table: row count}");
  need("runs_with_rows", m.contains("runs_with_rows") && m["runs_with_rows"].is_number_unsigned(), "a count");
  if (m.contains("schema") && !m["schema"].is_object())
    MergeFail(path + ": key \"schema\" must be an object {table: schema}, got " + m["schema"].dump());
  const long long count = m["shard_count"].get<long long>(), index = m["shard_index"].get<long long>();
  const long long total = m["runs_total"].get<long long>();
  if (count < 1 || count > 1000000) MergeFail(path + ": shard_count must lie in [1, 1000000], got " + std::to_string(count));
  if (index < 0 || index >= count)
    MergeFail(path + ": shard_index " + std::to_string(index) + " is outside [0, " + std::to_string(count) + ")");
  if (total < 0 || total > 100000000) MergeFail(path + ": runs_total out of range");
  const Schemas schemas = ShardSchemas(m, path, sweep);
  for (const auto& t : m["tables"]) {
    if (!t.is_string() || !schemas.count(t.get<std::string>()) || (sweep && !m["headers"].contains(t.get<std::string>())))
      MergeFail(path + ": unknown table " + t.dump() + " in \"tables\"");
    const std::string table = t.get<std::string>();
    if (!m["rows"].contains(table) || !m["rows"][table].is_number_unsigned())
      MergeFail(path + ": \"rows\" has no count for table " + t.dump());
  }
  return schemas;
}

// A schema the shard records (sets of this program record one) must be the program's, table by
// table: checked once its tables have been read, which the faults of their files come before.
void CheckRecordedSchema(const json& m, const std::string& path, const Schemas& schemas) {
  if (!m.contains("schema")) return;
  for (const auto& t : m["tables"]) {
    const std::string table = t.get<std::string>();
    if (m["schema"].value(table, json()) != schemas.at(table).Text())
      MergeFail(path + ": the schema of table \"" + table + "\" is " + m["schema"].value(table, json()).dump() +
                ", this program writes \"" + schemas.at(table).Text() + "\"");
  }
}

}  // namespace

json MergeShards(const std::vector<std::string>& dirs, const std::string& out, bool allow_partial) {
  if (dirs.empty()) throw ConfigError("merge needs at least one shard directory");
  json first;
  std::string first_path;
  Schemas schemas;
  std::set<long long> shards;
  std::map<long long, std::string> run_owner;  // run id → the file:line that has it
  std::map<std::string, std::vector<std::pair<long long, std::string>>> rows;
  std::set<std::string> seen_dirs;
  long long runs_merged = 0;
  for (const auto& d : dirs) {
    std::error_code ec;
    const std::string canon = std::filesystem::weakly_canonical(d, ec).string();
    if (!seen_dirs.insert(ec ? d : canon).second) MergeFail(d + " is given twice");
    const std::string mpath = d + "/manifest.json";
    if (!std::filesystem::is_regular_file(mpath, ec)) MergeFail(d + " is not a reproduce output (no manifest.json)");
    const json m = ReadJsonFile(mpath);
    const Schemas shard_schemas = CheckManifestSchema(m, mpath);
    if (first.is_null()) {
      first = m;
      first_path = mpath;
      schemas = shard_schemas;
    }
    if (ManifestKind(m, mpath) != ManifestKind(first, first_path))
      MergeFail(mpath + ": a " + ManifestKind(m, mpath) + " shard, but " + first_path + " is a " +
                ManifestKind(first, first_path) + " shard");
    const bool sweep = ManifestKind(m, mpath) == "sweep";
    // The settings every shard must share: reproduce's options, or the sweep's grid.
    const std::vector<const char*> same = sweep ? std::vector<const char*>{"grid_digest", "headers", "columns", "shard_count", "runs_total"}
                                                : std::vector<const char*>{"quick", "backends", "experiments", "shard_count", "runs_total"};
    if (sweep)
      for (const auto& [t, h] : m["headers"].items()) {
        (void)h;
        rows[t];  // a sweep's tables are written even when a shard has no rows
      }
    for (const char* k : same)
      if (m[k] != first[k])
        MergeFail(mpath + ": \"" + k + "\" is " + m[k].dump() + ", but " + first_path + " has " + first[k].dump());
    const long long index = m["shard_index"].get<long long>(), count = m["shard_count"].get<long long>();
    const long long total = m["runs_total"].get<long long>();
    if (!shards.insert(index).second) MergeFail(mpath + ": shard " + std::to_string(index + 1) + " is given twice");
    const long long expected_runs = static_cast<long long>(
        ShardRunCount(static_cast<size_t>(total), static_cast<int>(index), static_cast<int>(count)));
    if (m["runs_in_shard"].get<long long>() != expected_runs)
      MergeFail(mpath + ": runs_in_shard is " + m["runs_in_shard"].dump() + ", shard " + std::to_string(index + 1) + "/" +
                std::to_string(count) + " of " + std::to_string(total) + " runs has " + std::to_string(expected_runs));
    runs_merged += m["runs_in_shard"].get<long long>();
    std::set<long long> ids_here;
    for (const auto& table_j : m["tables"]) {
      const std::string table = table_j.get<std::string>();
      const std::string cpath = d + "/" + table + ".csv";
      std::ifstream csv(cpath, std::ios::binary);
      if (!std::filesystem::is_regular_file(cpath, ec)) MergeFail("missing " + cpath + " (listed in " + mpath + ")");
      if (!csv) MergeFail("cannot read " + cpath);
      std::string text((std::istreambuf_iterator<char>(csv)), std::istreambuf_iterator<char>());
      if (text.empty()) MergeFail(cpath + ": empty file (expected the header line)");
      if (text.back() != '\n') MergeFail(cpath + ": the last line is cut off (no final newline)");
      std::istringstream lines(text);
      std::string line;
      std::getline(lines, line);
      const std::string header = "run," + shard_schemas.at(table).Header();
      if (line != header) MergeFail(cpath + ":1: header is \"" + line + "\", expected \"" + header + "\"");
      const size_t columns = static_cast<size_t>(std::count(header.begin(), header.end(), ',')) + 1;
      long long n = 0;
      for (int lineno = 2; std::getline(lines, line); ++lineno) {
        const std::string at = cpath + ":" + std::to_string(lineno);
        if (line.empty()) MergeFail(at + ": empty line");
        const size_t fields = static_cast<size_t>(std::count(line.begin(), line.end(), ',')) + 1;
        if (fields != columns)
          MergeFail(at + ": " + std::to_string(fields) + " fields, the header has " + std::to_string(columns));
        const std::string id_text = line.substr(0, line.find(','));
        long long id = -1;
        try {
          id = ParseInteger(id_text, "run id", 0, total - 1);
        } catch (const ConfigError&) {
          MergeFail(at + ": run id \"" + id_text + "\" is not an integer in [0, " + std::to_string(total) + ")");
        }
        if (!InShard(static_cast<size_t>(id), static_cast<int>(index), static_cast<int>(count)))
          MergeFail(at + ": run " + std::to_string(id) + " does not belong to shard " + std::to_string(index + 1) + "/" +
                    std::to_string(count));
        if (ids_here.insert(id).second) {
          const auto [it, fresh] = run_owner.emplace(id, at);
          if (!fresh) MergeFail(at + ": run " + std::to_string(id) + " is also in " + it->second);
        }
        rows[table].push_back({id, line});
        ++n;
      }
      const long long declared = m["rows"][table].get<long long>();
      if (n != declared)
        MergeFail(cpath + ": " + std::to_string(n) + " rows, " + mpath + " records " + std::to_string(declared));
    }
    if (static_cast<long long>(ids_here.size()) != m["runs_with_rows"].get<long long>())
      MergeFail(d + ": rows of " + std::to_string(ids_here.size()) + " runs, " + mpath + " records " +
                m["runs_with_rows"].dump() + " runs with rows");
    CheckRecordedSchema(m, mpath, shard_schemas);
  }
  const long long count = first["shard_count"].get<long long>();
  std::vector<long long> missing;
  for (long long k = 0; k < count; ++k)
    if (!shards.count(k)) missing.push_back(k + 1);
  if (!missing.empty() && !allow_partial) {
    std::string list;
    for (size_t i = 0; i < missing.size() && i < 10; ++i) list += (i ? ", " : "") + std::to_string(missing[i]);
    MergeFail(std::to_string(missing.size()) + " of " + std::to_string(count) + " shards missing (shard " + list +
              (missing.size() > 10 ? ", ..." : "") + "); pass --allow-partial to merge fewer");
  }
  EnsureDirectory(out);
  std::vector<std::string> written;
  json row_counts = json::object(), hashes = json::object();
  for (auto& [table, r] : rows) {
    std::stable_sort(r.begin(), r.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::string body;
    for (const auto& x : r) body += x.second + '\n';
    const std::string text = WriteTableFile(out, table, schemas.at(table), body);
    written.push_back(table);
    row_counts[table] = r.size();
    hashes[table + ".csv"] = ContentHash(text);
  }
  json m = first;
  // A merged set has no journal of its own (its shards have theirs) and its own file hashes.
  m.erase("journal");
  m.erase("runs_resumed");
  m["files"] = hashes;
  m["schema"] = SchemaJson(schemas, written);
  m["shard_index"] = 0;
  m["merged_from"] = dirs;
  m["shard_count"] = 1;
  m["tables"] = written;
  m["rows"] = row_counts;
  m["runs_with_rows"] = run_owner.size();
  m["runs_in_shard"] = runs_merged;
  m["partial"] = !missing.empty();
  if (!missing.empty()) {
    m["missing_shards"] = missing;
    m["merged_shard_count"] = count;
  }
  WriteFileAtomic(out + "/manifest.json", m.dump(2) + "\n");
  return m;
}

}  // namespace epinet
