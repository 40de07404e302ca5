// `umbrella-fab bench layout` (layout_study.hpp).
#include "umbrella/studies/layout_study.hpp"

#include <spdlog/spdlog.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/design/extreme_cases.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/studies/layout_bench.hpp"

namespace umbrella::studies {
namespace {

namespace fs = std::filesystem;

constexpr const char* kLargeCase = "hemisphere-350";  // design::extreme_cases' 300+ umbrella design

std::string pct(double v) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(1) << 100 * v << " %";
  return os.str();
}

nlohmann::json run_json(const LayoutBenchRun& r) {
  nlohmann::json per = nlohmann::json::array();
  for (const auto& c : r.per_container)
    per.push_back({{"label", c.label},
                   {"parts", c.parts},
                   {"utilisation", bench_json_number(c.utilisation)},
                   {"pile_utilisation", bench_json_number(c.pile_utilisation)},
                   {"full_density", bench_json_number(c.full_density)},
                   {"used_height_mm", bench_json_number(c.used_height_mm)}});
  return {{"method", r.method},
          {"ok", r.ok()},
          {"error", r.error},
          {"error_is_input", r.ok() ? nlohmann::json(nullptr) : nlohmann::json(r.input_error)},
          {"seconds", bench_json_number(r.seconds)},
          {"arrange_seconds", bench_json_number(r.arrange_seconds)},
          {"parts", r.parts},
          {"containers", r.containers},
          {"utilisation", bench_json_number(r.utilisation)},
          {"pile_utilisation", bench_json_number(r.pile_utilisation)},
          {"per_container", per}};
}

// "1000 x 600 mm sheet", "340 x 340 x 600 mm bed, 8 copies".
std::string container_text(const LayoutBenchRow& row) {
  std::ostringstream o;
  o << row.width_mm << " x ";
  if (row.container == "bed") o << row.depth_mm << " x ";
  o << row.height_mm << " mm " << row.container;
  if (row.container == "bed") o << ", " << row.copies << (row.copies == 1 ? " copy" : " copies");
  return o.str();
}

std::string per_container_text(const LayoutBenchRun& r) {
  std::string s;
  for (const auto& c : r.per_container) s += (s.empty() ? "" : ";") + bench_number(c.utilisation, 4);
  return s;
}

void write_reports(const std::string& out, const std::vector<LayoutBenchRow>& rows,
                   const LayoutBenchOptions& opt) {
  std::ostringstream csv, md;
  csv << "# umbrella-fab bench layout; units: lengths mm, times s (wall clock, this process), utilisation "
         "fractions (CNC: part area / sheet area; SLS: parts volume / used bed volume), ratios layout / "
         "shelf baseline\n"
      << "design,umbrellas,process,container,width_mm,height_mm,depth_mm,copies,method,ok,parts,containers,"
         "seconds,arrange_seconds,utilisation,utilisation_per_container,pile_utilisation,time_ratio,"
         "arrange_time_ratio,utilisation_ratio,pile_utilisation_ratio,error\n";
  for (const auto& row : rows)
    for (const LayoutBenchRun* r : {&row.layout, &row.baseline}) {
      const bool base = r == &row.baseline;
      csv << csv_quote(row.design) << ',' << row.umbrellas << ',' << row.process << ',' << row.container
          << ',' << row.width_mm << ',' << row.height_mm << ',' << row.depth_mm << ',' << row.copies << ','
          << r->method << ',' << (r->ok() ? 1 : 0) << ',' << r->parts << ',' << r->containers << ','
          << bench_number(r->seconds, 6) << ',' << bench_number(r->arrange_seconds, 6) << ','
          << bench_number(r->utilisation, 6) << ',' << per_container_text(*r) << ','
          << bench_number(r->pile_utilisation, 6) << ',' << (base ? "1" : bench_number(row.time_ratio, 6))
          << ',' << (base ? "1" : bench_number(row.arrange_time_ratio, 6)) << ','
          << (base ? "1" : bench_number(row.utilisation_ratio, 6)) << ','
          << (base ? (std::isfinite(row.pile_utilisation_ratio) ? "1" : "-")
                   : bench_number(row.pile_utilisation_ratio, 6))
          << ',' << csv_quote(r->error) << '\n';
    }

  md << "# Layout benchmark: libnest2d against a shelf packing\n\n"
     << "`umbrella-fab bench layout`: for each design and process, the layout (`layout`: libnest2d "
        "sheet nesting for CNC, the height-band bed arrangement for SLS) and the shelf-packing baseline "
        "of the same parts (boxes tallest first in rows, no rotation), both validated, run one after "
        "the other in this process. CNC: "
     << bench_number(opt.sheet.sheet_width_mm, 6) << " x " << bench_number(opt.sheet.sheet_height_mm, 6)
     << " mm sheets, margin and spacing from the profile; utilisation = part area / sheet area (overall: "
        "/ all sheets used), pile = part area / bounding box of each sheet's footprints (overall: / the sum "
        "of those boxes). SLS: the profile's bed; utilisation = parts volume / used bed volume (floor area "
        "x highest top). Time = wall time of the call (arrangement + validation), single thread. Ratios: "
        "layout / baseline (utilisation > 1 and time < 1 favour the layout).\n\n"
     << "| design | umbrellas | process | container | parts | layout: sheets/beds | utilisation | pile | "
        "time "
        "(s) | shelf: sheets/beds | utilisation | pile | time (s) | utilisation x shelf | pile x shelf | "
        "time x shelf |\n"
     << "|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& row : rows) {
    const auto& a = row.layout;
    const auto& b = row.baseline;
    auto cells = [](const LayoutBenchRun& r) {
      if (!r.ok()) return std::string("failed | - | - | -");
      return std::to_string(r.containers) + " | " + pct(r.utilisation) + " | " + pct(r.pile_utilisation) +
             " | " + bench_number(r.seconds);
    };
    md << "| " << md_escape(row.design) << " | " << row.umbrellas << " | " << row.process << " | "
       << container_text(row) << " | "
       << (a.ok()   ? std::to_string(a.parts)
           : b.ok() ? std::to_string(b.parts)
                    : "-")
       << " | " << cells(a) << " | " << cells(b) << " | " << bench_number(row.utilisation_ratio) << " | "
       << bench_number(row.pile_utilisation_ratio) << " | " << bench_number(row.time_ratio, 4) << " |\n";
  }
  md << "\n## Per sheet / bed\n\n";
  for (const auto& row : rows) {
    md << "- **" << md_escape(row.design) << ", " << row.process << "** (" << container_text(row)
       << "; parts built in " << bench_number(row.parts_seconds) << " s)\n";
    for (const LayoutBenchRun* r : {&row.layout, &row.baseline}) {
      md << "  - " << r->method << ": ";
      if (!r->ok()) {
        md << "failed: " << md_escape(r->error) << "\n";
        continue;
      }
      md << "arrangement " << bench_number(r->arrange_seconds) << " s; ";
      for (std::size_t i = 0; i < r->per_container.size(); ++i) {
        const auto& c = r->per_container[i];
        md << (i ? ", " : "") << c.label << " " << c.parts << " parts " << pct(c.utilisation);
        if (std::isfinite(c.pile_utilisation)) md << " (pile " << pct(c.pile_utilisation) << ")";
        if (std::isfinite(c.used_height_mm))
          md << " (used height " << bench_number(c.used_height_mm, 4) << " mm, " << pct(c.full_density)
             << " of the bed)";
      }
      md << "\n";
    }
  }
  nlohmann::json list = nlohmann::json::array();
  for (const auto& row : rows)
    list.push_back({{"design", row.design},
                    {"umbrellas", row.umbrellas},
                    {"process", row.process},
                    {"container", row.container},
                    {"width_mm", row.width_mm},
                    {"height_mm", row.height_mm},
                    {"depth_mm", row.depth_mm},
                    {"copies", row.copies},
                    {"parts_seconds", bench_json_number(row.parts_seconds)},
                    {"layout", run_json(row.layout)},
                    {"baseline", run_json(row.baseline)},
                    {"time_ratio", bench_json_number(row.time_ratio)},
                    {"arrange_time_ratio", bench_json_number(row.arrange_time_ratio)},
                    {"utilisation_ratio", bench_json_number(row.utilisation_ratio)},
                    {"pile_utilisation_ratio", bench_json_number(row.pile_utilisation_ratio)}});
  const std::string base = (fs::path(out) / "layout").string();
  core::write_file_atomically(base + ".csv", [&](std::ostream& os) { os << csv.str(); });
  core::write_file_atomically(base + ".md", [&](std::ostream& os) { os << md.str(); });
  io::write_json(
      base + ".json",
      {{"format", "umbrella-fab/bench-layout"},
       {"version", 1},
       {"units",
        {{"length", "mm"},
         {"time", "s (wall clock)"},
         {"utilisation", "fraction; CNC: part area / sheet area, SLS: parts volume / used bed volume"},
         {"pile_utilisation", "fraction; CNC: part area / bounding box of the sheet's footprints"},
         {"ratios", "layout / shelf baseline, same process"}}},
       {"rows", list}});
  spdlog::info("wrote {}.csv/.md/.json", base);
}

}  // namespace

StudyStatus run_layout_study(const LayoutStudyOptions& o,
                             std::vector<std::pair<std::string, core::Design>> designs) {
  UMBRELLA_REQUIRE(!designs.empty() || !o.no_large,
                   "bench layout: no design (give design files, or leave out --no-large)");
  LayoutBenchOptions opt;
  opt.sheet.sheet_width_mm = o.sheet_width_mm;
  opt.sheet.sheet_height_mm = o.sheet_height_mm;
  opt.sheet.rotations_deg = o.rotations_deg;
  opt.sheet.validate();
  opt.bed.rotations_deg = opt.sheet.rotations_deg;
  opt.bed.validate();
  std::vector<fab::ProcessProfile> profiles;
  for (const auto& p : o.processes) profiles.push_back(fab::load_profile(p));
  fs::create_directories(o.out);

  const std::size_t given = designs.size();
  if (!o.no_large) {
    for (const auto& c : design::extreme_cases(true))
      if (c.name == kLargeCase) {
        spdlog::info("bench layout: generating {} ({})", c.name, c.description);
        designs.emplace_back(std::string(kLargeCase) + " (generated)", c.make_design());
      }
    UMBRELLA_REQUIRE_AS(Error, designs.size() == given + 1,
                        "bench layout: design::extreme_cases has no case ", kLargeCase);
  }

  std::vector<LayoutBenchRow> rows;
  bool broken = false;
  for (const auto& [label, d] : designs)
    for (const auto& prof : profiles)
      for (int copies : prof.process == fab::Process::Sls ? o.copies : std::vector<int>{1}) {
        spdlog::info("bench layout: {} ({} umbrellas), {}{}", label, d.umbrellas.size(), prof.name,
                     prof.process == fab::Process::Sls ? str_cat(", ", copies, " copies") : "");
        opt.bed.copies = copies;
        rows.push_back(bench_layout(d, label, prof, opt));
        const auto& r = rows.back();
        for (const LayoutBenchRun* run : {&r.layout, &r.baseline}) {
          if (run->ok())
            spdlog::info("  {}: {} parts on {} {}s, utilisation {:.2f} %, {:.3f} s", run->method, run->parts,
                         run->containers, r.container, 100 * run->utilisation, run->seconds);
          else
            spdlog::warn("  {} failed: {}", run->method, run->error);
          broken = broken || (!run->ok() && !run->input_error);
        }
        if (std::isfinite(r.pile_utilisation_ratio))
          spdlog::info("  layout / shelf: utilisation x{:.3f}, pile x{:.3f}, time x{:.1f}",
                       r.utilisation_ratio, r.pile_utilisation_ratio, r.time_ratio);
        else if (std::isfinite(r.utilisation_ratio))
          spdlog::info("  layout / shelf: utilisation x{:.3f}, time x{:.1f}", r.utilisation_ratio,
                       r.time_ratio);
      }
  write_reports(o.out, rows, opt);
  return broken ? StudyStatus::Failed : StudyStatus::Ok;
}

}  // namespace umbrella::studies
