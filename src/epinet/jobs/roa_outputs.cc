// The outputs of `epinet roa` (jobs/roa_job.h, docs/roa.md): its CSVs, roa.json, the plot and
// the summary for stdout.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "epinet/core/format.h"
#include "epinet/core/io.h"
#include "epinet/core/subprocess.h"
#include "epinet/jobs/roa_job.h"

namespace epinet {

using json = nlohmann::json;

void WriteRoaOutputs(const std::string& dir, const RoaResult& r) {
  EnsureDirectory(dir);
  std::ostringstream csv;
  csv << "controller,plant,ix,iy,x,y,outcome,time_to_return_s,limit_steps\n";
  for (const RoaController& c : r.controllers)
    for (const auto& [pname, pts] : {std::pair<const char*, const std::vector<RoaPoint>*>{"mujoco", &c.mujoco},
                                     {"linearised", &c.linearised}})
      for (const RoaPoint& p : *pts)
        csv << c.name << ',' << pname << ',' << p.ix << ',' << p.iy << ',' << CsvNumber(p.x) << ',' << CsvNumber(p.y)
            << ',' << p.outcome << ',' << CsvNumber(p.time_to_return) << ',' << p.limit_steps << '\n';
  WriteFileAtomic(dir + "/roa.csv", csv.str());
  std::ostringstream sum;
  sum << "controller,plant,returned,fell,diverged,limit,stayed,returned_fraction,basin_area,basin_along_x_at_y0\n";
  const nlohmann::json& ctrls = r.summary["controllers"];
  for (const RoaController& c : r.controllers)
    for (const char* pname : {"mujoco", "linearised"}) {
      const json& j = ctrls[c.name]["plants"][pname];
      sum << c.name << ',' << pname;
      for (const char* k : {"returned", "fell", "diverged", "limit", "stayed"})
        sum << ',' << j["counts"].value(k, 0L);
      const json& b = j["basin_along_x_at_y0"];
      sum << ',' << CsvNumber(j["returned_fraction"].get<double>()) << ',' << CsvNumber(j["basin_area"].get<double>())
          << ',' << (b.is_null() ? std::string("nan") : CsvNumber(b.get<double>())) << '\n';
    }
  WriteFileAtomic(dir + "/roa_summary.csv", sum.str());
  std::ostringstream cert;
  cert << "controller,source,available,level,at_sampled_bound,decreases_on_linearisation,samples_slice,"
          "samples_full,violations,inside,inside_not_returned,slice_fraction,basin_fraction,certified_area,"
          "ellipse_area,samples_trajectory\n";
  for (const RoaCertificate& c : r.certificates) {
    cert << c.controller << ',' << c.source << ',' << (c.available ? 1 : 0);
    if (!c.available) {
      cert << ",nan,0,0,0,0,0,0,0,nan,nan,nan,nan,0\n";
      continue;
    }
    const double cell = r.summary["cell_area"].get<double>();
    cert << ',' << CsvNumber(c.level) << ',' << (c.at_sampled_bound ? 1 : 0) << ','
         << (c.decreases_on_linearisation ? 1 : 0) << ',' << c.samples_slice << ',' << c.samples_full << ','
         << c.violations << ',' << c.inside << ',' << c.inside_not_returned << ',' << CsvNumber(c.slice_fraction) << ','
         << CsvNumber(c.basin_fraction) << ',' << CsvNumber(c.inside * cell) << ',' << CsvNumber(c.ellipse_area)
         << ',' << c.samples_trajectory << '\n';
  }
  WriteFileAtomic(dir + "/certificates.csv", cert.str());
  WriteFileAtomic(dir + "/roa.json", r.summary.dump(2) + "\n");
}

std::string PlotRoa(const std::string& dir) {
  const std::string e = RunScript("plot_roa.py", dir);
  return e.empty() ? e : e + ": roa.png not made (the CSV/JSON are written)";
}

std::string RoaSummaryText(const RoaResult& r) {
  std::ostringstream o;
  char buf[320];
  const json& sm = r.summary;
  std::snprintf(buf, sizeof buf, "epinet roa: %s, slice %s [%g, %g] %s x %s [%g, %g] %s, %dx%d grid, %d steps\n",
                sm["plant"].get<std::string>().c_str(), r.x.name.c_str(), r.x.lo, r.x.hi, r.x.unit.c_str(),
                r.y.name.c_str(), r.y.lo, r.y.hi, r.y.unit.c_str(), r.points, r.points, r.steps);
  o << buf;
  o << "  controller              returned on MuJoCo   on the linearisation   basin at " << r.y.name << " = 0 ("
    << r.x.unit << ")\n";
  for (const RoaController& c : r.controllers) {
    const json& j = sm["controllers"][c.name]["plants"];
    const json& b = j["mujoco"]["basin_along_x_at_y0"];
    std::snprintf(buf, sizeof buf, "  %-22s %8.1f %%  %18.1f %%   %s\n", c.name.c_str(),
                  100 * j["mujoco"]["returned_fraction"].get<double>(),
                  100 * j["linearised"]["returned_fraction"].get<double>(),
                  b.is_null() ? "none" : Format("%g", b.get<double>()).c_str());
    o << buf;
  }
  o << "  certified (sampled) inner estimates: V < level decreases along MuJoCo's one-period map\n";
  for (const RoaCertificate& c : r.certificates) {
    if (!c.available) {
      std::snprintf(buf, sizeof buf, "  %-22s %-10s none: %s\n", c.controller.c_str(), c.source.c_str(),
                    c.why_not.c_str());
    } else {
      std::snprintf(buf, sizeof buf, "  %-22s %-10s %5.1f %% of the slice, %5.1f %% of the basin%s%s\n",
                    c.controller.c_str(), c.source.c_str(), 100 * c.slice_fraction,
                    std::isfinite(c.basin_fraction) ? 100 * c.basin_fraction : 0.0,
                    c.at_sampled_bound ? " (no violation sampled)" : "",
                    c.inside_not_returned ? Format(" — %ld certified starts did not return", c.inside_not_returned).c_str()
                                          : "");
    }
    o << buf;
  }
  return o.str();
}

}  // namespace epinet
