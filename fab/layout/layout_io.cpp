// Writing a CNC sheet layout: per-sheet DXF + SVG and layout.json (issue #7).
#include <cstdio>
#include <filesystem>
#include <map>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/fab/layout/layout.hpp"
#include "umbrella/io/json_io.hpp"

namespace umbrella::fab {

namespace {
std::string sheet_stem(const LayoutSheet& s, int index_in_group) {
  char b[160];
  std::snprintf(b, sizeof b, "%s-T%.1f-sheet%02d", s.material.c_str(), s.thickness_mm, index_in_group);
  return b;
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
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  UMBRELLA_REQUIRE_AS(IoError, fs::is_directory(dir), "-o: cannot create folder ", dir);
  std::map<std::pair<std::string, double>, int> per_group;
  for (std::size_t s = 0; s < L.sheets.size(); ++s) {
    auto& S = L.sheets[s];
    const int n = ++per_group[{S.material, S.thickness_mm}];
    const std::string stem = (fs::path(dir) / sheet_stem(S, n)).string();
    S.dxf = stem + ".dxf";
    S.svg = stem + ".svg";
    io::write_dxf_r12(S.dxf, layout_sheet_document(set, prof, L, static_cast<int>(s)));
    const std::string svg = layout_sheet_svg(set, L, static_cast<int>(s));
    core::write_file_atomically(S.svg, [&](std::ostream& os) { os << svg; });
  }
  io::write_json((fs::path(dir) / "layout.json").string(), layout_json(set, prof, L));
}

}  // namespace umbrella::fab
