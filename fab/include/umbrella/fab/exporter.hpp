#pragma once
// The whole fabrication export of one design: parts -> solids -> STEP / STL / 3MF / DXF / G-code /
// BOM, with a report of what was written, the design-rule checks and timings.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "umbrella/fab/cnc/toolpaths.hpp"
#include "umbrella/fab/parts/bom.hpp"
#include "umbrella/fab/parts/design_rules.hpp"
#include "umbrella/fab/parts/one_piece.hpp"
#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/io/step_writer.hpp"

namespace umbrella::fab {

struct ExportOptions {
  std::string step_path;         ///< STEP assembly of every part ("" = none)
  std::string stl_path;          ///< STL of the printed piece (plates + arm pairs)
  bool split_stl = false;        ///< one STL per part: <stem>-<part with / as _>.stl
  std::string spacers_stl_path;  ///< STL of all spacers
  std::string threemf_path;      ///< 3MF of the printed piece: one object, or one per part with --split
  std::string dxf_dir;           ///< CNC sheets (cnc profiles only)
  io::DxfVersion dxf_version = io::DxfVersion::R12;
  std::string gcode_dir;  ///< one G-code program per CNC sheet (cnc profiles only)
  GcodeDialect gcode_dialect = GcodeDialect::Grbl;
  std::string bom_csv_path;  ///< BOM (+ -assembly.csv and .json beside it)
  /// The deployment plan's order and support posts, for the BOM and the assembly map (bom.hpp).
  std::optional<DeploymentOrder> deployment;
  io::StepOptions step;
  /// SLS only: the printed piece as one Boolean union (fuse_one_piece) instead of the parts' shells.
  /// STL and 3MF then hold the fused solid, STEP one product "one-piece" (spacers: --spacers).
  bool fuse = false;
  OnePieceOptions one_piece;
  /// Throws InvalidInput when nothing is requested, --split lacks --stl / --3mf, or --fuse is given
  /// with --split or without --stl, --3mf or --step.
  void validate() const;
};

struct ExportReport {
  std::size_t parts = 0;
  std::size_t umbrellas = 0;
  std::vector<std::string> files;
  DesignRuleReport rules;  ///< SLS profiles only (empty otherwise)
  ToolpathReport toolpaths;
  int stl_triangles = 0;  ///< triangles of the printed piece (STL and 3MF alike)
  bool fused = false;
  OnePiece one_piece;  ///< with --fuse only (its solid included)
  double seconds_parts = 0, seconds_solids = 0, seconds_fuse = 0, seconds_step = 0, seconds_stl = 0,
         seconds_dxf = 0;
  nlohmann::json to_json() const;
};

ExportReport export_design(const core::Design& d, const ProcessProfile& profile,
                           const ExportOptions& options);

/// Meshes one part's solid; throws GeometryError naming the part when the mesh is not closed and
/// consistently oriented (used by every STL writer: export and the SLS bed layout).
core::TriangleMesh checked_mesh(const io::Solid& solid, const Part& part, const io::MeshOptions& options);
/// The same for any named solid (the fused one-piece print).
core::TriangleMesh checked_mesh(const io::Solid& solid, const std::string& name,
                                const io::MeshOptions& options);

/// The STL file name of one part for --split: "<stem>-U012_plate-top.stl".
std::string split_stl_path(const std::string& stl_path, const std::string& part);

}  // namespace umbrella::fab
