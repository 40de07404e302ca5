#pragma once
// Assembly documents: bill of materials (part counts, sheet area, print volume, spacer heights per
// umbrella) and the assembly map (which beam joins which plates and neighbours), as CSV and JSON.
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/io/csv.hpp"

namespace umbrella::fab {

/// One row per part: part, kind, material, umbrella, thickness_mm, outline_area_mm2, volume_mm3,
/// mass_g, length_mm (spacers and arm pairs), size_x_mm, size_y_mm.
io::CsvTable bom_table(const PartSet& parts, const ProcessProfile& profile);
/// One row per beam: beam, part, x_joint, top_umbrella, top_plate, bottom_umbrella, bottom_plate,
/// top_rest_length_mm, bottom_rest_length_mm, piece_length_mm.
io::CsvTable assembly_table(const PartSet& parts);
/// Summary: counts per kind, sheet area per material (parts) and `sheet_area_mm2` if given,
/// print volume, spacer heights per umbrella, and the assembly map.
nlohmann::json bom_json(const PartSet& parts, const ProcessProfile& profile, double stock_sheet_area_mm2 = 0);

/// Writes `csv_path`, the assembly map beside it (<stem>-assembly.csv) and <stem>.json.
/// Returns the written paths.
std::vector<std::string> write_bom(const std::string& csv_path, const PartSet& parts,
                                   const ProcessProfile& profile, double stock_sheet_area_mm2 = 0);

}  // namespace umbrella::fab
