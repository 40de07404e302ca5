#include "umbrella/fab/exporter.hpp"

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "umbrella/core/error.hpp"
#include "umbrella/fab/parts/bom.hpp"
#include "umbrella/io/stl_io.hpp"
#include "umbrella/io/threemf.hpp"

namespace umbrella::fab {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

core::TriangleMesh checked_mesh(const io::Solid& s, const std::string& name, const io::MeshOptions& mo) {
  core::TriangleMesh m = io::triangulate(s, mo, name);
  const io::MeshCheck c = io::check_mesh(m);
  UMBRELLA_REQUIRE_AS(GeometryError, c.ok(), name, ": mesh not watertight/oriented (", c.boundary_edges,
                      " boundary, ", c.non_manifold_edges, " non-manifold, ", c.misoriented_edges,
                      " misoriented edges, volume ", c.volume_mm3, " mm3)");
  return m;
}

core::TriangleMesh checked_mesh(const io::Solid& s, const Part& p, const io::MeshOptions& mo) {
  return checked_mesh(s, p.name, mo);
}

void ExportOptions::validate() const {
  UMBRELLA_REQUIRE(
      !step_path.empty() || !stl_path.empty() || !threemf_path.empty() || !spacers_stl_path.empty() ||
          !dxf_dir.empty() || !gcode_dir.empty() || !bom_csv_path.empty(),
      "export: nothing to write (give --step, --stl, --3mf, --spacers, --dxf-dir, --gcode or --bom)");
  UMBRELLA_REQUIRE(!split_stl || !stl_path.empty() || !threemf_path.empty(), "--split needs --stl or --3mf");
  UMBRELLA_REQUIRE(!fuse || !split_stl, "--fuse writes the printed piece as one solid: it excludes --split");
  UMBRELLA_REQUIRE(!fuse || !stl_path.empty() || !threemf_path.empty() || !step_path.empty(),
                   "--fuse needs --stl, --3mf or --step");
  step.validate();
  one_piece.fuse.validate();
}

std::string split_stl_path(const std::string& stl_path, const std::string& part) {
  namespace fs = std::filesystem;
  const fs::path p(stl_path);
  std::string n = part;
  for (char& c : n)
    if (c == '/') c = '_';
  return (p.parent_path() / (p.stem().string() + "-" + n + ".stl")).string();
}

ExportReport export_design(const core::Design& d, const ProcessProfile& prof, const ExportOptions& o) {
  o.validate();
  UMBRELLA_REQUIRE(!o.fuse || prof.process == Process::Sls, "--fuse: profile ", prof.name,
                   " is not an SLS profile; only the one-piece print (process \"sls\") is fused");
  ExportReport rep;
  auto t0 = std::chrono::steady_clock::now();
  PartOptions po;
  po.spacers = true;
  const PartSet set = build_parts(d, prof, po);
  rep.parts = set.parts.size();
  rep.umbrellas = d.umbrellas.size();
  rep.seconds_parts = seconds_since(t0);
  if (prof.process == Process::Sls) rep.rules = check_design_rules(set, prof);

  const bool meshes = !o.stl_path.empty() || !o.threemf_path.empty() || !o.spacers_stl_path.empty();
  std::vector<io::Solid> solids;
  if (!o.step_path.empty() || meshes) {
    t0 = std::chrono::steady_clock::now();
    solids = build_solids(set);
    rep.seconds_solids = seconds_since(t0);
  }
  if (o.fuse) {
    t0 = std::chrono::steady_clock::now();
    rep.one_piece = fuse_one_piece(set, solids, o.one_piece);
    rep.fused = true;
    rep.seconds_fuse = seconds_since(t0);
  }
  if (!o.step_path.empty()) {
    t0 = std::chrono::steady_clock::now();
    std::vector<io::StepPart> sp;
    if (o.fuse) {
      // One product: the print is one object for the service; the spacers are in --spacers.
      sp.push_back({"one-piece", rep.one_piece.solid, prof.arm_material.name, prof.arm_material.color});
    } else {
      for (std::size_t i = 0; i < set.parts.size(); ++i) {
        const MaterialSpec& m = material_of(prof, set.parts[i]);
        sp.push_back({set.parts[i].name, solids[i], m.name, m.color});
      }
    }
    io::StepOptions so = o.step;
    if (so.assembly_name == io::StepOptions{}.assembly_name)
      so.assembly_name = d.name.empty() ? "umbrella-mesh" : d.name;
    io::write_step(o.step_path, sp, so);
    rep.files.push_back(o.step_path);
    rep.seconds_step = seconds_since(t0);
  }
  if (meshes) {
    // STL and 3MF are written from the same checked meshes: their triangles are identical.
    t0 = std::chrono::steady_clock::now();
    const bool printed = !o.stl_path.empty() || !o.threemf_path.empty();
    const std::string piece_name = d.name.empty() ? "umbrella-mesh" : d.name;
    core::TriangleMesh piece, spacers;
    std::vector<io::NamedMesh> objects;  // 3MF: one per part with --split, else the piece
    if (o.fuse && printed) {
      piece = checked_mesh(rep.one_piece.solid, "one-piece", prof.mesh);
      rep.stl_triangles = static_cast<int>(piece.faces.size());
    }
    for (std::size_t i = 0; i < set.parts.size(); ++i) {
      const Part& p = set.parts[i];
      const bool is_spacer = p.kind == PartKind::Spacer;
      if (is_spacer && o.spacers_stl_path.empty()) continue;
      if (!is_spacer && (!printed || o.fuse)) continue;
      core::TriangleMesh m = checked_mesh(solids[i], p, prof.mesh);
      if (is_spacer) {
        io::append_mesh(spacers, m);
        continue;
      }
      rep.stl_triangles += static_cast<int>(m.faces.size());
      if (o.split_stl) {
        if (!o.stl_path.empty()) {
          const std::string path = split_stl_path(o.stl_path, p.name);
          io::write_stl_binary(path, m, p.name);
          rep.files.push_back(path);
        }
        if (!o.threemf_path.empty()) objects.push_back({p.name, std::move(m)});
      } else {
        io::append_mesh(piece, m);
      }
    }
    if (!o.stl_path.empty() && !o.split_stl) {
      io::write_stl_binary(o.stl_path, piece, d.name + " " + prof.name + (o.fuse ? " fused" : ""));
      rep.files.push_back(o.stl_path);
    }
    if (!o.threemf_path.empty()) {
      if (!o.split_stl) objects.push_back({piece_name, std::move(piece)});
      io::write_3mf(o.threemf_path, objects);
      rep.files.push_back(o.threemf_path);
    }
    if (!o.spacers_stl_path.empty()) {
      io::write_stl_binary(o.spacers_stl_path, spacers, d.name + " spacers");
      rep.files.push_back(o.spacers_stl_path);
    }
    rep.seconds_stl = seconds_since(t0);
  }
  if (!o.dxf_dir.empty() || !o.gcode_dir.empty()) {
    t0 = std::chrono::steady_clock::now();
    CncOutputOptions co;
    co.dxf_dir = o.dxf_dir;
    co.dxf_version = o.dxf_version;
    co.gcode_dir = o.gcode_dir;
    co.gcode_dialect = o.gcode_dialect;
    rep.toolpaths = write_cnc_sheets(set, prof, co);
    for (const auto& s : rep.toolpaths.sheets) {
      if (!s.file.empty()) rep.files.push_back(s.file);
      if (!s.gcode_file.empty()) rep.files.push_back(s.gcode_file);
    }
    rep.seconds_dxf = seconds_since(t0);
  }
  if (!o.bom_csv_path.empty())
    for (const auto& f : write_bom(o.bom_csv_path, set, prof, rep.toolpaths.sheet_area_mm2,
                                   o.deployment ? &*o.deployment : nullptr))
      rep.files.push_back(f);
  return rep;
}

nlohmann::json ExportReport::to_json() const {
  nlohmann::json j = {{"units", "mm"},
                      {"parts", parts},
                      {"umbrellas", umbrellas},
                      {"files", files},
                      {"stl_triangles", stl_triangles},
                      {"sheets", toolpaths.sheets.size()},
                      {"sheet_area_mm2", toolpaths.sheet_area_mm2},
                      {"toolpath_length_mm", toolpaths.cut_length_mm},
                      {"gcode",
                       {{"contours", toolpaths.gcode_contours},
                        {"passes", toolpaths.gcode_passes},
                        {"tab_lifts", toolpaths.gcode_tab_lifts},
                        {"skipped_back_pockets", toolpaths.gcode_skipped_back_pockets}}},
                      {"seconds",
                       {{"parts", seconds_parts},
                        {"solids", seconds_solids},
                        {"fuse", seconds_fuse},
                        {"step", seconds_step},
                        {"stl", seconds_stl},
                        {"dxf", seconds_dxf}}}};
  if (!rules.checks.empty()) j["design_rules"] = rules.to_json();
  if (fused) j["one_piece"] = one_piece.to_json();
  return j;
}

}  // namespace umbrella::fab
