// Writing an SLS bed layout: bedNN.stl, bedNN.3mf and bedNN.svg per bed, and bed.json (issue #7).
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/fab/exporter.hpp"
#include "umbrella/fab/layout/bed_layout.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/stl_io.hpp"
#include "umbrella/io/threemf.hpp"

namespace umbrella::fab {

using core::Mat3;
using core::Vec3;
using nlohmann::json;

namespace {
json mat_json(const Mat3& M) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({M(r, 0), M(r, 1), M(r, 2)});
  return rows;
}
json vec_json(const Vec3& v) {
  return json{v.x(), v.y(), v.z()};
}
Mat3 mat_from(const json& j) {
  UMBRELLA_REQUIRE(j.is_array() && j.size() == 3, "expected a 3 x 3 matrix (rows)");
  Mat3 M;
  for (int r = 0; r < 3; ++r) {
    UMBRELLA_REQUIRE(j[r].is_array() && j[r].size() == 3, "expected a 3 x 3 matrix (rows)");
    for (int c = 0; c < 3; ++c) M(r, c) = j[r][c].get<double>();
  }
  return M;
}
Vec3 vec_from(const json& j) {
  UMBRELLA_REQUIRE(j.is_array() && j.size() == 3, "expected [x, y, z]");
  return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}
std::string bed_stem(int bed) {
  char b[32];
  std::snprintf(b, sizeof b, "bed%02d", bed + 1);
  return b;
}
}  // namespace

json bed_layout_to_json(const BedLayout& L) {
  json j;
  j["format"] = "umbrella-fab/bed-layout";
  j["version"] = 1;
  j["units"] = "mm";
  j["design"] = L.design;
  j["profile"] = L.profile;
  j["bed"] = {{"width", L.width_mm}, {"depth", L.depth_mm}, {"height", L.height_mm}};
  j["gap"] = L.gap_mm;
  j["margin"] = L.margin_mm;
  j["copies"] = L.copies;
  j["placement"] =
      "bed = matrix * rest + translation, matrix = Rz(rotation_deg) * orientation; bed origin at a floor "
      "corner, z up";
  j["parts_volume_mm3"] = L.parts_volume_mm3;
  j["density_used"] = L.density_used;
  j["density_full"] = L.density_full;
  j["nest_seconds"] = L.nest_seconds;
  j["stl_triangles"] = L.triangles;
  json bodies = json::array();
  for (const auto& b : L.bodies)
    bodies.push_back({{"name", b.name}, {"parts", b.parts}, {"volume_mm3", b.volume_mm3}});
  j["bodies"] = bodies;
  json beds = json::array();
  for (std::size_t i = 0; i < L.beds.size(); ++i) {
    const BedInfo& B = L.beds[i];
    beds.push_back({{"index", i},
                    {"stl", std::filesystem::path(B.stl).filename().string()},
                    {"3mf", std::filesystem::path(B.threemf).filename().string()},
                    {"svg", std::filesystem::path(B.svg).filename().string()},
                    {"bands", B.bands},
                    {"used_height", B.used_height_mm},
                    {"parts_volume_mm3", B.parts_volume_mm3},
                    {"density_used", B.density_used},
                    {"density_full", B.density_full}});
  }
  j["beds"] = beds;
  json bands = json::array();
  for (std::size_t i = 0; i < L.bands.size(); ++i)
    bands.push_back({{"index", i},
                     {"bed", L.bands[i].bed},
                     {"z0", L.bands[i].z0_mm},
                     {"height", L.bands[i].height_mm},
                     {"placements", L.bands[i].placements}});
  j["bands"] = bands;
  json placed = json::array();
  for (const auto& p : L.placed)
    placed.push_back({{"object", placement_object_name(L, p)},
                      {"body", L.bodies[p.body].name},
                      {"body_index", p.body},
                      {"copy", p.copy},
                      {"bed", p.bed},
                      {"band", p.band},
                      {"orientation", p.orientation},
                      {"rotation_deg", p.rotation_deg},
                      {"matrix", mat_json(p.matrix)},
                      {"translation", vec_json(p.translation)},
                      {"min", vec_json(p.lo)},
                      {"max", vec_json(p.hi)}});
  j["placements"] = placed;
  return j;
}

BedLayout bed_layout_from_json(const json& j) {
  BedLayout L;
  try {
    UMBRELLA_REQUIRE(j.at("format") == "umbrella-fab/bed-layout" && j.at("version") == 1,
                     "bed.json: format: expected umbrella-fab/bed-layout version 1");
    UMBRELLA_REQUIRE(j.at("units") == "mm", "bed.json: units: expected \"mm\"");
    L.design = j.at("design").get<std::string>();
    L.profile = j.at("profile").get<std::string>();
    L.width_mm = j.at("bed").at("width").get<double>();
    L.depth_mm = j.at("bed").at("depth").get<double>();
    L.height_mm = j.at("bed").at("height").get<double>();
    L.gap_mm = j.at("gap").get<double>();
    L.margin_mm = j.at("margin").get<double>();
    L.copies = j.at("copies").get<int>();
    L.parts_volume_mm3 = j.at("parts_volume_mm3").get<double>();
    L.density_used = j.at("density_used").get<double>();
    L.density_full = j.at("density_full").get<double>();
    L.nest_seconds = j.at("nest_seconds").get<double>();
    L.triangles = j.at("stl_triangles").get<int>();
    for (const auto& b : j.at("bodies")) {
      BedBody body;
      body.name = b.at("name").get<std::string>();
      body.parts = b.at("parts").get<std::vector<std::string>>();
      body.volume_mm3 = b.at("volume_mm3").get<double>();
      L.bodies.push_back(body);
    }
    for (const auto& b : j.at("beds")) {
      BedInfo B;
      B.stl = b.at("stl").get<std::string>();
      B.threemf = b.value("3mf", std::string());  // absent in layouts written before the 3MF
      B.svg = b.at("svg").get<std::string>();
      B.bands = b.at("bands").get<std::vector<int>>();
      B.used_height_mm = b.at("used_height").get<double>();
      B.parts_volume_mm3 = b.at("parts_volume_mm3").get<double>();
      B.density_used = b.at("density_used").get<double>();
      B.density_full = b.at("density_full").get<double>();
      L.beds.push_back(B);
    }
    for (const auto& b : j.at("bands")) {
      BedBand band;
      band.bed = b.at("bed").get<int>();
      band.z0_mm = b.at("z0").get<double>();
      band.height_mm = b.at("height").get<double>();
      band.placements = b.at("placements").get<std::vector<int>>();
      L.bands.push_back(band);
    }
    for (const auto& p : j.at("placements")) {
      BedPlacement pp;
      pp.body = p.at("body_index").get<int>();
      UMBRELLA_REQUIRE(pp.body >= 0 && pp.body < static_cast<int>(L.bodies.size()) &&
                           L.bodies[pp.body].name == p.at("body").get<std::string>(),
                       "bed.json: placements: body ", p.at("body").dump(), " does not match body_index ",
                       pp.body);
      pp.copy = p.at("copy").get<int>();
      pp.bed = p.at("bed").get<int>();
      pp.band = p.at("band").get<int>();
      pp.orientation = p.at("orientation").get<std::string>();
      pp.rotation_deg = p.at("rotation_deg").get<double>();
      pp.matrix = mat_from(p.at("matrix"));
      pp.translation = vec_from(p.at("translation"));
      pp.lo = vec_from(p.at("min"));
      pp.hi = vec_from(p.at("max"));
      L.placed.push_back(pp);
    }
  } catch (const json::exception& e) {
    throw InvalidInput(std::string("bed.json: ") + e.what());
  }
  return L;
}

void write_bed_layout(const PartSet& set, const ProcessProfile& prof, BedLayout& L, const std::string& dir) {
  namespace fs = std::filesystem;
  validate_bed(set, L);
  std::error_code ec;
  fs::create_directories(dir, ec);
  UMBRELLA_REQUIRE_AS(IoError, fs::is_directory(dir), "-o: cannot create folder ", dir);
  // Every part is meshed once (checked closed and oriented) and instanced per placement.
  const std::vector<io::Solid> solids = build_solids(set);
  std::vector<core::TriangleMesh> body_mesh(L.bodies.size());
  for (std::size_t b = 0; b < L.bodies.size(); ++b)
    for (const auto& name : L.bodies[b].parts) {
      std::size_t i = 0;
      while (i < set.parts.size() && set.parts[i].name != name) ++i;
      UMBRELLA_REQUIRE_AS(Error, i < set.parts.size(), "bed layout: unknown part ", name);
      io::append_mesh(body_mesh[b], checked_mesh(solids[i], set.parts[i], prof.mesh));
    }
  L.triangles = 0;
  for (std::size_t bed = 0; bed < L.beds.size(); ++bed) {
    // One mesh per placement: merged for the STL, kept apart (named) for the 3MF so a slicer
    // sees every body as its own object.
    core::TriangleMesh mesh;
    std::vector<io::NamedMesh> objects;
    for (const auto& pp : L.placed) {
      if (pp.bed != static_cast<int>(bed)) continue;
      core::TriangleMesh m = body_mesh[pp.body];
      for (auto& v : m.vertices) v = pp.matrix * v + pp.translation;
      io::append_mesh(mesh, m);
      objects.push_back({placement_object_name(L, pp), std::move(m)});
    }
    BedInfo& B = L.beds[bed];
    const std::string stem = (fs::path(dir) / bed_stem(static_cast<int>(bed))).string();
    B.stl = stem + ".stl";
    B.threemf = stem + ".3mf";
    B.svg = stem + ".svg";
    char name[128];
    std::snprintf(name, sizeof name, "%s bed %d/%d %gx%gx%g mm", L.profile.c_str(), static_cast<int>(bed) + 1,
                  static_cast<int>(L.beds.size()), L.width_mm, L.depth_mm, L.height_mm);
    io::write_stl_binary(B.stl, mesh, name);
    io::write_3mf(B.threemf, objects);
    L.triangles += static_cast<int>(mesh.faces.size());
    const std::string svg = bed_svg(L, set, static_cast<int>(bed));
    core::write_file_atomically(B.svg, [&](std::ostream& os) { os << svg; });
  }
  io::write_json((fs::path(dir) / "bed.json").string(), bed_layout_to_json(L));
  // A previous layout in this folder with more beds would leave its later beds behind, looking
  // like part of this one.
  for (int bed = static_cast<int>(L.beds.size());; ++bed) {
    const fs::path stem = fs::path(dir) / bed_stem(bed);
    bool any = false;
    for (const char* ext : {".stl", ".3mf", ".svg"}) any = fs::remove(stem.string() + ext, ec) || any;
    if (!any) break;
  }
}

}  // namespace umbrella::fab
