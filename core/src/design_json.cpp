#include "umbrella/core/design_json.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/core/json_text.hpp"

namespace umbrella::core {
using nlohmann::json;

namespace {

// ---- writing -------------------------------------------------------------------------------
json vec(const Vec3& v) {
  return json::array({v.x(), v.y(), v.z()});
}

json mesh_to_json(const TriangleMesh& m) {
  json v = json::array(), f = json::array();
  for (const auto& p : m.vertices) v.push_back(vec(p));
  for (const auto& t : m.faces) f.push_back({t[0], t[1], t[2]});
  return {{"units", "mm"}, {"vertices", v}, {"faces", f}};
}

json attachments_to_json(const std::vector<LeafAttachment>& atts) {
  json a = json::array();
  for (const auto& x : atts) a.push_back({{"segment", x.segment}, {"offset", vec(x.offset)}});
  return a;
}

// ---- reading with field paths in every message ----------------------------------------------
[[noreturn]] void bad(const std::string& where, const std::string& what) {
  throw InvalidInput(str_cat(where, ": ", what));
}

const json& member(const json& j, const std::string& where, const char* key) {
  if (!j.is_object()) bad(where, "expected an object");
  auto it = j.find(key);
  if (it == j.end()) bad(where, str_cat("missing key \"", key, "\""));
  return *it;
}

double num(const json& j, const std::string& where) {
  if (!j.is_number()) bad(where, "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) bad(where, "not a finite number");
  return v;
}
double num(const json& j, const std::string& where, const char* key) {
  return num(member(j, where, key), where + "." + key);
}
double num_or(const json& j, const std::string& where, const char* key, double def) {
  return j.contains(key) ? num(j, where, key) : def;
}
int integer(const json& j, const std::string& where) {
  if (!j.is_number_integer()) bad(where, "expected an integer");
  return j.get<int>();
}
int integer(const json& j, const std::string& where, const char* key) {
  return integer(member(j, where, key), where + "." + key);
}
bool boolean(const json& j, const std::string& where, const char* key, bool def) {
  if (!j.contains(key)) return def;
  const json& v = j.at(key);
  if (!v.is_boolean()) bad(where + "." + key, "expected true or false");
  return v.get<bool>();
}
std::string text(const json& j, const std::string& where, const char* key, const char* def = nullptr) {
  if (!j.contains(key)) {
    if (def) return def;
    bad(where, str_cat("missing key \"", key, "\""));
  }
  const json& v = j.at(key);
  if (!v.is_string()) bad(where + "." + key, "expected a string");
  return v.get<std::string>();
}
const json& array(const json& j, const std::string& where) {
  if (!j.is_array()) bad(where, "expected an array");
  return j;
}
const json& array(const json& j, const std::string& where, const char* key) {
  return array(member(j, where, key), where + "." + key);
}
Vec3 vec3(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) bad(where, "expected 3 numbers");
  return {num(j[0], where + "[0]"), num(j[1], where + "[1]"), num(j[2], where + "[2]")};
}
std::optional<Vec3> opt_vec3(const json& j, const std::string& where, const char* key) {
  if (!j.contains(key) || j.at(key).is_null()) return std::nullopt;
  return vec3(j.at(key), where + "." + key);
}

TriangleMesh mesh_from_json(const json& j, const std::string& where) {
  TriangleMesh m;
  if (j.is_null()) return m;
  const std::string units = text(j, where, "units", "mm");
  if (units != "mm") bad(where + ".units", str_cat("expected \"mm\", got \"", units, "\""));
  const json& v = array(j, where, "vertices");
  const json& f = array(j, where, "faces");
  m.vertices.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    m.vertices.push_back(vec3(v[i], str_cat(where, ".vertices[", i, "]")));
  for (std::size_t i = 0; i < f.size(); ++i) {
    const std::string w = str_cat(where, ".faces[", i, "]");
    if (!f[i].is_array() || f[i].size() != 3) bad(w, "expected 3 vertex indices");
    std::array<int, 3> t{};
    for (int k = 0; k < 3; ++k) {
      t[k] = integer(f[i][k], w);
      if (t[k] < 0 || t[k] >= static_cast<int>(m.vertices.size()))
        bad(w, str_cat("vertex index ", t[k], " out of range (", m.vertices.size(), " vertices)"));
    }
    m.faces.push_back(t);
  }
  return m;
}

std::vector<LeafAttachment> attachments_from_json(const json& j, const std::string& where) {
  std::vector<LeafAttachment> out;
  array(j, where);
  for (std::size_t k = 0; k < j.size(); ++k) {
    const std::string w = str_cat(where, "[", k, "]");
    out.push_back({integer(j[k], w, "segment"), vec3(member(j[k], w, "offset"), w + ".offset")});
  }
  return out;
}

}  // namespace

json design_to_json(const Design& d) {
  json j;
  j["format"] = Design::kFormat;
  j["version"] = Design::kVersion;
  j["units"] = "mm";
  j["name"] = d.name;
  j["source"] = {
      {"kind", d.source.kind}, {"file", d.source.file}, {"reference_scale_mm", d.source.reference_scale_mm}};
  const auto& p = d.params;
  j["params"] = {{"thickness_mm", p.thickness},
                 {"width_mm", p.width},
                 {"plate_edge_mm", p.plate_edge},
                 {"arm_plate_edge_offset_mm", p.arm_plate_edge_offset},
                 {"arm_joint_offset_mm", p.arm_joint_offset},
                 {"margin_mm", p.margin},
                 {"target_spacing_factor", p.target_spacing_factor},
                 {"min_height_mm", p.min_height},
                 {"pivots", p.pivots}};
  json mats = json::array();
  for (const auto& m : d.materials)
    mats.push_back({{"name", m.name},
                    {"young_modulus_mpa", m.young_modulus},
                    {"poisson_ratio", m.poisson_ratio},
                    {"density_kg_m3", m.density}});
  j["materials"] = mats;
  json joints = json::array();
  for (const auto& jt : d.joints) {
    json o = {{"kind", to_string(jt.kind)},
              {"label", jt.label},
              {"position", vec(jt.position)},
              {"bisector", vec(jt.frame.b)},
              {"normal", vec(jt.frame.n)},
              {"alpha", jt.alpha},
              {"umbrellas", jt.umbrellas},
              {"leaf_a", attachments_to_json(jt.leaf_a)},
              {"leaf_b", attachments_to_json(jt.leaf_b)},
              {"boundary", jt.boundary},
              {"target", jt.target ? vec(*jt.target) : json(nullptr)}};
    if (!jt.rigid()) o["angle_bounds"] = {jt.bounds.lo, jt.bounds.hi};
    joints.push_back(o);
  }
  j["joints"] = joints;
  json segs = json::array();
  for (const auto& s : d.segments)
    segs.push_back({{"joints", {s.joints[0], s.joints[1]}},
                    {"kind", to_string(s.kind)},
                    {"label", s.label},
                    {"normal", vec(s.normal)},
                    {"width_mm", s.width},
                    {"thickness_mm", s.thickness},
                    {"material", s.material}});
  j["segments"] = segs;
  json ums = json::array();
  for (const auto& u : d.umbrellas)
    ums.push_back({{"top_joint", u.top_joint},
                   {"bottom_joint", u.bottom_joint},
                   {"top_height_mm", u.top_height},
                   {"bottom_height_mm", u.bottom_height},
                   {"scale_factor", u.scale_factor},
                   {"flip", u.flip},
                   {"plate_target", u.plate_target ? vec(*u.plate_target) : json(nullptr)},
                   {"boundary_target", u.boundary_target ? vec(*u.boundary_target) : json(nullptr)}});
  j["umbrellas"] = ums;
  j["target"] = mesh_to_json(d.target);
  j["footprint"] = mesh_to_json(d.footprint);
  return j;
}

Design design_from_json(const json& j) {
  const std::string root = "design";
  if (!j.is_object()) bad(root, "expected a JSON object");
  const std::string format = text(j, root, "format");
  if (format != Design::kFormat)
    bad("format", str_cat("expected \"", Design::kFormat, "\", got \"", format, "\""));
  const int version = integer(j, root, "version");
  if (version != Design::kVersion)
    bad("version",
        str_cat("this program reads version ", Design::kVersion, ", the file is version ", version));
  const std::string units = text(j, root, "units", "mm");
  if (units != "mm") bad("units", str_cat("expected \"mm\", got \"", units, "\""));

  Design d;
  d.name = text(j, root, "name", "");
  if (j.contains("source")) {
    const json& s = j["source"];
    d.source.kind = text(s, "source", "kind", "");
    d.source.file = text(s, "source", "file", "");
    d.source.reference_scale_mm = num_or(s, "source", "reference_scale_mm", 0.0);
  }
  const json& p = member(j, root, "params");
  d.params.thickness = num(p, "params", "thickness_mm");
  d.params.width = num(p, "params", "width_mm");
  d.params.plate_edge = num(p, "params", "plate_edge_mm");
  d.params.arm_plate_edge_offset = num(p, "params", "arm_plate_edge_offset_mm");
  d.params.arm_joint_offset = num(p, "params", "arm_joint_offset_mm");
  d.params.margin = num_or(p, "params", "margin_mm", 0.0);
  d.params.target_spacing_factor = num(p, "params", "target_spacing_factor");
  d.params.min_height = num(p, "params", "min_height_mm");
  d.params.pivots = boolean(p, "params", "pivots", true);

  const json& mats = array(j, root, "materials");
  for (std::size_t i = 0; i < mats.size(); ++i) {
    const std::string w = str_cat("materials[", i, "]");
    Material m;
    m.name = text(mats[i], w, "name", "");
    m.young_modulus = num(mats[i], w, "young_modulus_mpa");
    m.poisson_ratio = num(mats[i], w, "poisson_ratio");
    m.density = num_or(mats[i], w, "density_kg_m3", 900.0);
    d.materials.push_back(m);
  }
  const json& joints = array(j, root, "joints");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string w = str_cat("joints[", i, "]");
    const json& o = joints[i];
    Joint jt;
    try {
      jt.kind = joint_kind_from_string(text(o, w, "kind"));
    } catch (const InvalidInput& e) {
      bad(w + ".kind", e.what());
    }
    jt.label = text(o, w, "label", "");
    jt.position = vec3(member(o, w, "position"), w + ".position");
    jt.frame.b = vec3(member(o, w, "bisector"), w + ".bisector");
    jt.frame.n = vec3(member(o, w, "normal"), w + ".normal");
    jt.alpha = num_or(o, w, "alpha", 0.0);
    for (std::size_t k = 0; k < array(o, w, "umbrellas").size(); ++k)
      jt.umbrellas.push_back(integer(o["umbrellas"][k], str_cat(w, ".umbrellas[", k, "]")));
    jt.leaf_a = attachments_from_json(member(o, w, "leaf_a"), w + ".leaf_a");
    jt.leaf_b = attachments_from_json(member(o, w, "leaf_b"), w + ".leaf_b");
    jt.boundary = boolean(o, w, "boundary", false);
    jt.target = opt_vec3(o, w, "target");
    if (!jt.rigid()) {
      const json& b = member(o, w, "angle_bounds");
      if (!b.is_array() || b.size() != 2) bad(w + ".angle_bounds", "expected [lo, hi]");
      jt.bounds = {num(b[0], w + ".angle_bounds[0]"), num(b[1], w + ".angle_bounds[1]")};
    }
    d.joints.push_back(std::move(jt));
  }
  const json& segs = array(j, root, "segments");
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const std::string w = str_cat("segments[", i, "]");
    const json& o = segs[i];
    Segment s;
    const json& je = member(o, w, "joints");
    if (!je.is_array() || je.size() != 2) bad(w + ".joints", "expected [start, end]");
    s.joints = {integer(je[0], w + ".joints[0]"), integer(je[1], w + ".joints[1]")};
    try {
      s.kind = segment_kind_from_string(text(o, w, "kind"));
    } catch (const InvalidInput& e) {
      bad(w + ".kind", e.what());
    }
    s.label = text(o, w, "label", "");
    s.normal = vec3(member(o, w, "normal"), w + ".normal");
    s.width = num(o, w, "width_mm");
    s.thickness = num(o, w, "thickness_mm");
    s.material = integer(o, w, "material");
    d.segments.push_back(s);
  }
  const json& ums = array(j, root, "umbrellas");
  for (std::size_t i = 0; i < ums.size(); ++i) {
    const std::string w = str_cat("umbrellas[", i, "]");
    const json& o = ums[i];
    Umbrella u;
    u.top_joint = integer(o, w, "top_joint");
    u.bottom_joint = integer(o, w, "bottom_joint");
    u.top_height = num(o, w, "top_height_mm");
    u.bottom_height = num(o, w, "bottom_height_mm");
    u.scale_factor = num_or(o, w, "scale_factor", 1.0);
    u.flip = boolean(o, w, "flip", false);
    u.plate_target = opt_vec3(o, w, "plate_target");
    u.boundary_target = opt_vec3(o, w, "boundary_target");
    d.umbrellas.push_back(u);
  }
  if (j.contains("target")) d.target = mesh_from_json(j["target"], "target");
  if (j.contains("footprint")) d.footprint = mesh_from_json(j["footprint"], "footprint");
  validate(d);
  return d;
}

Design read_design(const std::string& path) {
  const json j = read_json_file(path);
  try {
    return design_from_json(j);
  } catch (const InvalidInput& e) {
    throw InvalidInput(str_cat(path, ": ", e.what()));
  }
}

void write_design(const Design& d, const std::string& path) {
  validate(d);
  const std::string text = design_to_json(d).dump(1);
  write_file_atomically(path, [&](std::ostream& os) { os << text << '\n'; });
}

}  // namespace umbrella::core
