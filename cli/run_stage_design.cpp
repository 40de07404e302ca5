// The design stage of `run` (run_stages.hpp).
#include <spdlog/spdlog.h>

#include <filesystem>

#include "run_config.hpp"
#include "run_stages.hpp"
#include "shared.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/flat_svg.hpp"
#include "umbrella/design/from_target.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/mesh_io.hpp"

namespace umbrella::cli::run {
namespace fs = std::filesystem;
using json = nlohmann::json;

void stage_design(const RunPaths& p, const RunOptions& o, const json& c) {
  const std::string name = fs::path(o.input).stem().stem().string();
  if (is_design_file(o.input)) {
    core::Design d = read_design_or_reference(o.input);
    core::write_design(d, p.path("design/design.json"));
    io::write_json(p.path("design/summary.json"), {{"units", "mm"},
                                                   {"source", o.input},
                                                   {"umbrellas", d.umbrellas.size()},
                                                   {"joints", d.joints.size()},
                                                   {"segments", d.segments.size()},
                                                   {"note", "design read from a file; no flattening"}});
    return;
  }
  const json& dc = c["design"];
  const std::string units = dc["units"];
  const core::TriangleMesh target = io::read_triangle_mesh(o.input, io::units_to_mm(units));
  design::DesignResult r;
  try {
    r = design::design_from_target(target, design_options(dc, name));
  } catch (const GeometryError& e) {
    throw GeometryError(str_cat(o.input, ": ", e.what()));
  }
  r.design.source.file = fs::path(o.input).filename().string();
  for (const auto& w : r.report.warnings) spdlog::warn("[design] {}", w);
  core::write_design(r.design, p.path("design/design.json"));
  design::write_flat_svg(p.path("design/flat.svg"), r);
  io::write_json(p.path("design/summary.json"), design_summary_json(r));
  spdlog::info("[design] {} umbrellas, scale factors {:.3f}..{:.3f}", r.report.cells, r.report.sigma_min,
               r.report.sigma_max);
}

}  // namespace umbrella::cli::run
