// Writing a CNC sheet layout: per-sheet DXF + SVG (+ G-code) and layout.json (issues #7, #19).
#include <cstdio>
#include <filesystem>
#include <map>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/fab/layout/layout.hpp"
#include "umbrella/io/json_io.hpp"

namespace umbrella::fab {

namespace {
// "<material>-T<t>-sheetNN" of every sheet in `dir`, NN counting within its material and thickness.
std::vector<std::string> sheet_stems(const LayoutReport& L, const std::string& dir) {
  std::map<std::pair<std::string, double>, int> per_group;
  std::vector<std::string> stems;
  for (const auto& S : L.sheets) {
    char b[160];
    std::snprintf(b, sizeof b, "%s-T%.1f-sheet%02d", S.material.c_str(), S.thickness_mm,
                  ++per_group[{S.material, S.thickness_mm}]);
    stems.push_back((std::filesystem::path(dir) / b).string());
  }
  return stems;
}
void create_folder(const std::string& dir, const char* option) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  UMBRELLA_REQUIRE_AS(IoError, std::filesystem::is_directory(dir), option, ": cannot create folder ", dir);
}
nlohmann::json layout_json(const PartSet& set, const ProcessProfile& prof, const LayoutReport& L) {
  nlohmann::json j;
  j["units"] = "mm";
  j["design"] = set.design_name;
  j["profile"] = prof.name;
  j["sheet"] = {{"width", L.sheet_width_mm}, {"height", L.sheet_height_mm}};
  j["margin"] = L.margin_mm;
  j["spacing"] = L.spacing_mm;
  j["tool_radius"] = L.tool_radius_mm;
  j["placement"] = "sheet = R(rotation_deg) * mirror_x(local) + [x, y]";
  j["grain"] = {{"arm", to_string(L.grain.arm)}, {"plate", to_string(L.grain.plate)}};
  j["utilisation"] = L.utilisation;
  j["nest_seconds"] = L.nest_seconds;
  nlohmann::json sheets = nlohmann::json::array();
  for (std::size_t s = 0; s < L.sheets.size(); ++s) {
    const auto& S = L.sheets[s];
    nlohmann::json names = nlohmann::json::array();
    for (int i : S.parts) names.push_back(L.placed[i].part);
    sheets.push_back({{"index", s},
                      {"material", S.material},
                      {"thickness", S.thickness_mm},
                      {"dxf", std::filesystem::path(S.dxf).filename().string()},
                      {"svg", std::filesystem::path(S.svg).filename().string()},
                      {"part_area_mm2", S.part_area_mm2},
                      {"utilisation", S.utilisation},
                      {"pile_width", S.pile_width_mm},
                      {"pile_height", S.pile_height_mm},
                      {"pile_utilisation", S.pile_utilisation},
                      {"parts", names}});
    if (!S.gcode.empty()) sheets.back()["gcode"] = std::filesystem::path(S.gcode).filename().string();
  }
  j["sheets"] = sheets;
  nlohmann::json parts = nlohmann::json::array();
  for (const auto& p : L.placed)
    parts.push_back({{"part", p.part},
                     {"sheet", p.sheet},
                     {"x", p.offset.x()},
                     {"y", p.offset.y()},
                     {"rotation_deg", p.rotation_deg},
                     {"mirrored", p.mirrored},
                     {"area_mm2", p.area_mm2}});
  j["parts"] = parts;
  return j;
}
}  // namespace

void write_layout(const PartSet& set, const ProcessProfile& prof, LayoutReport& L, const std::string& dir) {
  create_folder(dir, "-o");
  const std::vector<std::string> stems = sheet_stems(L, dir);
  for (std::size_t s = 0; s < L.sheets.size(); ++s) {
    auto& S = L.sheets[s];
    const std::string& stem = stems[s];
    S.dxf = stem + ".dxf";
    S.svg = stem + ".svg";
    io::write_dxf_r12(S.dxf, layout_sheet_document(set, prof, L, static_cast<int>(s)));
    const std::string svg = layout_sheet_svg(set, L, static_cast<int>(s));
    core::write_file_atomically(S.svg, [&](std::ostream& os) { os << svg; });
  }
  io::write_json((std::filesystem::path(dir) / "layout.json").string(), layout_json(set, prof, L));
}

GcodeReport write_layout_gcode(const PartSet& set, const ProcessProfile& prof, LayoutReport& L,
                               const std::string& dir, GcodeDialect dialect) {
  UMBRELLA_REQUIRE(prof.process == Process::Cnc, "--gcode: G-code needs a cnc profile (", prof.name, " is a ",
                   to_string(prof.process), " profile)");
  create_folder(dir, "--gcode");
  const std::vector<std::string> stems = sheet_stems(L, dir);
  GcodeReport total;
  for (std::size_t s = 0; s < L.sheets.size(); ++s) {
    L.sheets[s].gcode = stems[s] + ".nc";
    GcodeReport r;
    const std::string text = layout_sheet_gcode(set, prof, L, static_cast<int>(s), dialect, &r);
    core::write_file_atomically(L.sheets[s].gcode, [&](std::ostream& os) { os << text; });
    total.contours += r.contours;
    total.passes += r.passes;
    total.tab_lifts += r.tab_lifts;
    total.skipped_back_pockets += r.skipped_back_pockets;
    total.deepest_z_mm = std::min(total.deepest_z_mm, r.deepest_z_mm);
  }
  return total;
}

}  // namespace umbrella::fab
