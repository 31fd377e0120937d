#include "epinet/studies/table_schema.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <stdexcept>

namespace epinet {
namespace {

bool IsInt(std::string_view s) {
  if (!s.empty() && s[0] == '-') s.remove_prefix(1);
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

bool IsReal(std::string_view s) {
  if (s == "nan" || s == "inf" || s == "-inf") return true;
  if (s.empty() || s.size() > 64) return false;
  const std::string text(s);
  char* end = nullptr;
  errno = 0;
  std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && errno != ERANGE;
}

bool IsText(std::string_view s) { return s.find_first_of(",\"\n\r") == std::string_view::npos; }

bool Fits(ColumnType t, std::string_view cell) {
  switch (t) {
    case ColumnType::kInt: return IsInt(cell);
    case ColumnType::kReal: return IsReal(cell);
    case ColumnType::kFlag: return cell == "0" || cell == "1";
    case ColumnType::kText: return IsText(cell);
  }
  return false;
}

// What a cell of type t must be, for messages.
const char* Expected(ColumnType t) {
  switch (t) {
    case ColumnType::kInt: return "an integer";
    case ColumnType::kReal: return "a number";
    case ColumnType::kFlag: return "0 or 1";
    case ColumnType::kText: return "text without a comma, a quote or a line break";
  }
  return "";
}

ColumnType ParseType(std::string_view t, std::string_view column) {
  for (ColumnType c : {ColumnType::kInt, ColumnType::kReal, ColumnType::kFlag, ColumnType::kText})
    if (t == ToString(c)) return c;
  throw std::invalid_argument("column \"" + std::string(column) + "\": unknown type \"" + std::string(t) + "\"");
}

}  // namespace

const char* ToString(ColumnType t) {
  switch (t) {
    case ColumnType::kInt: return "int";
    case ColumnType::kReal: return "real";
    case ColumnType::kFlag: return "flag";
    case ColumnType::kText: return "text";
  }
  return "unknown";
}

std::string TableSchema::Header() const {
  std::string h;
  for (size_t i = 0; i < columns.size(); ++i) h += (i ? "," : "") + columns[i].name;
  return h;
}

std::string TableSchema::Text() const {
  std::string h = "run:int";
  for (const Column& c : columns) h += "," + c.name + ":" + ToString(c.type);
  return h;
}

std::string TableSchema::CheckRow(std::string_view row) const {
  size_t k = 0, start = 0;
  for (;; ++k) {
    const size_t comma = row.find(',', start);
    const std::string_view cell = row.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    if (k < columns.size() && !Fits(columns[k].type, cell))
      return "column " + columns[k].name + ": \"" + std::string(cell) + "\" is not " + Expected(columns[k].type);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (k + 1 != columns.size())
    return std::to_string(k + 1) + " fields, the table has " + std::to_string(columns.size()) + " columns";
  return "";
}

std::string TableSchema::Row(const std::map<std::string, std::string>& cells) const {
  std::string row;
  for (size_t i = 0; i < columns.size(); ++i) {
    const auto it = cells.find(columns[i].name);
    if (it == cells.end()) throw std::logic_error("no cell for column " + columns[i].name);
    row += (i ? "," : "") + it->second;
  }
  return row;
}

size_t TableSchema::Index(const std::string& name) const {
  for (size_t i = 0; i < columns.size(); ++i)
    if (columns[i].name == name) return i;
  throw std::logic_error("no column " + name);
}

TableSchema ParseSchema(std::string_view spec) {
  TableSchema s;
  size_t start = 0;
  for (;;) {
    const size_t comma = spec.find(',', start);
    const std::string_view item = spec.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    const size_t colon = item.find(':');
    Column c;
    c.name = std::string(item.substr(0, colon));
    if (c.name.empty()) throw std::invalid_argument("a column without a name in \"" + std::string(spec) + "\"");
    if (colon != std::string_view::npos) c.type = ParseType(item.substr(colon + 1), c.name);
    s.columns.push_back(std::move(c));
    if (comma == std::string_view::npos) return s;
    start = comma + 1;
  }
}

const Schemas& ReproduceSchemas() {
  static const Schemas schemas = [] {
    const std::vector<std::pair<const char*, const char*>> specs = {
        {"convergence", "plant,backend,seed:int,k:int,W_rel_err:real,J_ratio_minus_1:real,H_eval_err:real,dH_rel:real,status"},
        {"heatmap", "plant,backend,matrix,i:int,j:int,value:real"},
        {"w_elements", "plant,backend,k:int,element,value:real,optimum:real"},
        {"activity", "plant,backend,t:int,unit:int,x:real"},
        {"trajectories", "plant,backend,controller,t:int,time:real,q1:real,q2:real"},
        {"episode_length", "plant,backend,n:int,p:int,T:int,T_over_p:real,seed:int,status,W_rel_err:real,iterations:int"},
        {"threshold", "plant,n:int,p:int,T:int,T_minus_p:int,status,W_rel_err:real"},
        {"discount", "plant,backend,gamma:real,W_star_task_success:flag,W_star_final_error:real,W_star_rho:real,"
                     "learned_status,learned_W_rel_err:real,learned_task_success:flag"},
        {"discount_cost", "plant,backend,gamma:real,t:int,cost:real"},
        {"exploration", "plant,backend,sigma2:real,seed:int,status,W_rel_err:real,iterations:int,task_success:flag"},
        {"exploration_w", "plant,backend,sigma2:real,seed:int,element,value:real,optimum:real"},
        {"lesion_timing", "plant,backend,timing,k:int,lesioned:flag,rel_to_intact_opt:real,rel_to_lesioned_opt:real"},
        {"lesion_trajectories", "plant,backend,timing,condition,t:int,time:real,q1:real,q2:real"},
        {"robustness", "plant,backend,timing,percent:int,seed:int,subset:int,units,status,task_success:flag,"
                       "dare_task_success:flag,W_rel_err:real"},
        {"recovery", "plant,backend,timing,percent:int,seed:int,subset:int,units,status,task_success:flag,"
                     "dare_task_success:flag,W_rel_err:real"},
        {"samples", "plant,backend,strategy,seed:int,k:int,samples:int,W_rel_err:real"},
        {"anneal", "backend,seed:int,k:int,gamma:real,samples:int,W_rel_err:real,status,task_success:flag"},
        {"gap", "controller,plant,theta0_deg:real,success:flag,max_abs_theta_deg:real,cost:real"},
        {"gap_training", "controller,backend,theta0_max_deg:real,status,iterations:int,W_rel_err:real,"
                         "W_rel_err_paper:real,task_success:flag"},
        {"gap_openloop", "theta0_deg:real,mujoco_deg:real,linearised_deg:real,euler_deg:real"},
        {"gap_trajectories", "controller,plant,theta0_deg:real,time:real,theta_deg:real"},
        {"roa", "controller,plant,ix:int,iy:int,x:real,y:real,outcome,time_to_return:real"},
        {"roa_axes", "axis,name,unit,lo:real,hi:real,points:int"},
        {"roa_summary", "controller,plant,returned_fraction:real,basin_area:real,basin_x:real"},
        {"roa_certificates", "controller,source,available:flag,level:real,at_sampled_bound:flag,slice_fraction:real,"
                             "basin_fraction:real,inside_not_returned:int,violations:int,samples_full:int,p_xx:real,"
                             "p_xy:real,p_yy:real"},
        {"curriculum", "stage:int,theta0_max_deg:real,status,iterations:int,samples:int,W_rel_err:real,basin_deg:real,"
                       "returned_fraction:real,certified_fraction:real,task_success:flag"},
    };
    Schemas s;
    for (const auto& [name, spec] : specs) s[name] = ParseSchema(spec);
    return s;
  }();
  return schemas;
}

TableSchema SweepRunsSchema(const std::vector<std::string>& axes) {
  const TableSchema fixed = ParseSchema(
      "replicate:int,seed:int,status,iterations:int,W_rel_err:real,J_ratio:real,task_success:flag,samples:int,p:int,"
      "T:int,regression_bytes:real");
  TableSchema s;
  for (const std::string& a : axes) {
    const auto same = std::find_if(fixed.columns.begin(), fixed.columns.end(), [&](const Column& c) { return c.name == a; });
    s.columns.push_back({a, same == fixed.columns.end() ? ColumnType::kText : same->type});
  }
  for (const Column& c : fixed.columns)
    if (std::find(axes.begin(), axes.end(), c.name) == axes.end()) s.columns.push_back(c);
  return s;
}

TableSchema SweepTimingSchema() { return ParseSchema("wall_s:real,learn_s:real,s_per_iteration:real,peak_rss_kb:real"); }

Schemas SweepSchemas(const std::vector<std::string>& axes) {
  return {{"runs", SweepRunsSchema(axes)}, {"timing", SweepTimingSchema()}};
}

nlohmann::json SchemaJson(const Schemas& schemas, const std::vector<std::string>& tables) {
  nlohmann::json j = nlohmann::json::object();
  for (const std::string& t : tables) j[t] = schemas.at(t).Text();
  return j;
}

}  // namespace epinet
