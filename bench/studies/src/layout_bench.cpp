// `bench layout` core (issue #7): the layout against the shelf baseline on one design and process.
// See layout_bench.hpp for the definitions of the reported figures.
#include "umbrella/studies/layout_bench.hpp"

#include <cstdio>
#include <functional>

#include "umbrella/core/error.hpp"
#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/studies/study.hpp"

namespace umbrella::studies {

using fab::BedLayout;
using fab::LayoutReport;
using fab::PartSet;
using fab::Process;
using fab::ProcessProfile;

namespace {

LayoutBenchRun summarise(const std::string& method, const LayoutReport& L, double seconds) {
  LayoutBenchRun r;
  r.method = method;
  r.seconds = seconds;
  r.arrange_seconds = L.nest_seconds;
  r.parts = static_cast<int>(L.placed.size());
  r.containers = static_cast<int>(L.sheets.size());
  r.utilisation = L.utilisation;
  double area = 0, piles = 0;
  for (const auto& s : L.sheets) {
    area += s.part_area_mm2;
    piles += s.pile_width_mm * s.pile_height_mm;
    LayoutBenchContainer c;
    char label[96];
    std::snprintf(label, sizeof label, "%s %.1f mm", s.material.c_str(), s.thickness_mm);
    c.label = label;
    c.parts = static_cast<int>(s.parts.size());
    c.utilisation = s.utilisation;
    c.pile_utilisation = s.pile_utilisation;
    r.per_container.push_back(c);
  }
  r.pile_utilisation = area / piles;
  return r;
}

LayoutBenchRun summarise(const std::string& method, const BedLayout& L, double seconds) {
  LayoutBenchRun r;
  r.method = method;
  r.seconds = seconds;
  r.arrange_seconds = L.nest_seconds;
  r.parts = static_cast<int>(L.placed.size());
  r.containers = static_cast<int>(L.beds.size());
  r.utilisation = L.density_used;
  std::vector<int> bodies(L.beds.size(), 0);
  for (const auto& p : L.placed) ++bodies[p.bed];
  for (std::size_t b = 0; b < L.beds.size(); ++b) {
    LayoutBenchContainer c;
    c.label = "bed";
    c.parts = bodies[b];
    c.utilisation = L.beds[b].density_used;
    c.full_density = L.beds[b].density_full;
    c.used_height_mm = L.beds[b].used_height_mm;
    r.per_container.push_back(c);
  }
  return r;
}

// Runs one method; an umbrella::Error (a part that fits no sheet, a
// validator failure) becomes the run's error.
LayoutBenchRun guarded(const std::string& method, const std::function<LayoutBenchRun()>& run) {
  try {
    return run();
  } catch (const InvalidInput& e) {
    LayoutBenchRun r;
    r.method = method;
    r.error = e.what();
    r.input_error = true;
    return r;
  } catch (const Error& e) {
    LayoutBenchRun r;
    r.method = method;
    r.error = e.what();
    r.input_error = false;
    return r;
  }
}

}  // namespace

LayoutBenchRow bench_layout(const core::Design& d, const std::string& label, const ProcessProfile& prof,
                            const LayoutBenchOptions& opt) {
  LayoutBenchRow row;
  row.design = label;
  row.process = prof.name;
  row.umbrellas = static_cast<int>(d.umbrellas.size());
  const bool sls = prof.process == Process::Sls;
  row.container = sls ? "bed" : "sheet";
  if (sls) {
    row.width_mm = opt.bed.width_mm > 0 ? opt.bed.width_mm : prof.bed_width_mm;
    row.depth_mm = opt.bed.depth_mm > 0 ? opt.bed.depth_mm : prof.bed_depth_mm;
    row.height_mm = opt.bed.height_mm > 0 ? opt.bed.height_mm : prof.bed_height_mm;
    row.copies = opt.bed.copies;
  } else {
    row.width_mm = opt.sheet.sheet_width_mm;
    row.height_mm = opt.sheet.sheet_height_mm;
  }
  const auto tp = Clock::now();
  const PartSet parts = build_parts(d, prof);
  row.parts_seconds = seconds_since(tp);

  // The layout first, then the baseline: the layout pays for first touches of the parts' memory.
  // One timed, guarded run of a layout method (its time excludes building the parts).
  auto timed = [&](const char* method, const auto& layout_parts) {
    return guarded(method, [&] {
      const auto t0 = Clock::now();
      const auto L = layout_parts();
      return summarise(method, L, seconds_since(t0));
    });
  };
  if (sls) {
    row.layout = timed("libnest2d", [&] { return arrange_sls_bed(parts, prof, opt.bed); });
    row.baseline = timed("shelf", [&] { return shelf_pack_bed_baseline(parts, prof, opt.bed); });
  } else {
    row.layout = timed("libnest2d", [&] { return nest_cnc_sheets(parts, prof, opt.sheet); });
    row.baseline = timed("shelf", [&] { return shelf_pack_baseline(parts, prof, opt.sheet); });
  }
  if (row.layout.ok() && row.baseline.ok()) {
    row.time_ratio = row.layout.seconds / row.baseline.seconds;
    row.arrange_time_ratio = row.layout.arrange_seconds / row.baseline.arrange_seconds;
    row.utilisation_ratio = row.layout.utilisation / row.baseline.utilisation;
    row.pile_utilisation_ratio = row.layout.pile_utilisation / row.baseline.pile_utilisation;
  }
  return row;
}

}  // namespace umbrella::studies
