#pragma once
// Assembly documents: bill of materials (part counts, sheet area, print volume, spacer heights per
// umbrella) and the assembly map (which beam joins which plates and neighbours), as CSV and JSON.
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/io/csv.hpp"

namespace umbrella::fab {

/// A temporary support post of the deployment plan, as the BOM lists it.
struct SupportPostRow {
  std::string name;  ///< "S1", ...
  int joint = -1;
  double x_mm = 0, y_mm = 0;  ///< where it stands (target frame)
  double height_mm = 0;       ///< floor to the cup's rim
  double volume_mm3 = 0;
};

/// What a deployment plan (plan/plan.json) adds to the assembly documents: the plan step at
/// which each umbrella's spacer goes in, and the temporary support posts, placed before the
/// first step and removed after the last one that holds them.
struct DeploymentOrder {
  std::string source;              ///< the plan file, as the documents cite it
  std::string procedure;           ///< the plan's name, e.g. "all at once", "3 supports"
  int steps = 0;                   ///< number of steps of the plan
  std::map<int, int> spacer_step;  ///< umbrella -> 1-based step its spacer is fully in from
  std::vector<SupportPostRow> posts;
};

/// One row per part: part, kind, material, umbrella, thickness_mm, outline_area_mm2, volume_mm3,
/// mass_g, length_mm (spacers and arm pairs), size_x_mm, size_y_mm; with an `order`, a column
/// plan_step (spacers: the step they go in at; posts: 0, placed before the first step) and a row
/// per support post.
io::CsvTable bom_table(const PartSet& parts, const ProcessProfile& profile,
                       const DeploymentOrder* order = nullptr);
/// One row per beam: beam, part, x_joint, top_umbrella, top_plate, bottom_umbrella, bottom_plate,
/// top_rest_length_mm, bottom_rest_length_mm, piece_length_mm; with an `order`, the plan steps at
/// which the two umbrellas' spacers go in (top_spacer_step, bottom_spacer_step).
io::CsvTable assembly_table(const PartSet& parts, const DeploymentOrder* order = nullptr);
/// Summary: counts per kind, sheet area per material (parts) and `sheet_area_mm2` if given,
/// print volume, spacer heights per umbrella, and the assembly map; with an `order`, "deployment"
/// (the plan, its spacer steps and its posts) and each spacer's plan step.
nlohmann::json bom_json(const PartSet& parts, const ProcessProfile& profile, double stock_sheet_area_mm2 = 0,
                        const DeploymentOrder* order = nullptr);

/// Writes `csv_path`, the assembly map beside it (<stem>-assembly.csv) and <stem>.json.
/// Returns the written paths.
std::vector<std::string> write_bom(const std::string& csv_path, const PartSet& parts,
                                   const ProcessProfile& profile, double stock_sheet_area_mm2 = 0,
                                   const DeploymentOrder* order = nullptr);

}  // namespace umbrella::fab
