#include "umbrella/design/reference_import.hpp"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/core/json_text.hpp"

namespace umbrella::design {
using core::Vec3;
using nlohmann::json;

namespace {

[[noreturn]] void bad(const std::string& what) {
  throw InvalidInput(what);
}

const json& key(const json& r, const char* k) {
  auto it = r.find(k);
  if (it == r.end()) bad(str_cat("missing key \"", k, "\""));
  return *it;
}

const json& sized_array(const json& r, const char* k, std::size_t n) {
  const json& a = key(r, k);
  if (!a.is_array()) bad(str_cat("\"", k, "\" is not an array"));
  if (n != 0 && a.size() != n) bad(str_cat("\"", k, "\" has ", a.size(), " entries, expected ", n));
  return a;
}

double number(const json& v, const std::string& where) {
  if (!v.is_number()) bad(str_cat(where, " is not a number"));
  const double x = v.get<double>();
  if (!std::isfinite(x)) bad(str_cat(where, " is not finite"));
  return x;
}

double scalar(const json& r, const char* k) {
  return number(key(r, k), str_cat("\"", k, "\""));
}

Vec3 vec3(const json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 3) bad(str_cat(where, " is not a 3-vector"));
  return {number(v[0], where), number(v[1], where), number(v[2], where)};
}

int index(const json& v, const std::string& where, int n, const char* of) {
  if (!v.is_number_integer()) bad(str_cat(where, " is not an integer index"));
  const int i = v.get<int>();
  if (i < 0 || i >= n) bad(str_cat(where, " names ", of, " ", i, " but there are ", n));
  return i;
}

std::vector<int> uid_list(const json& v, const std::string& where, int nu) {
  std::vector<int> out;
  auto add = [&](const json& x) {
    if (!x.is_number_integer()) bad(str_cat(where, " is not an umbrella id"));
    const int u = x.get<int>();
    if (u == -1) return;  // "no neighbour" marker
    if (u < 0 || u >= nu) bad(str_cat(where, " names umbrella ", u, " but there are ", nu));
    out.push_back(u);
  };
  if (v.is_array())
    for (const auto& x : v) add(x);
  else
    add(v);
  return out;
}

core::TriangleMesh mesh(const json& r, const char* kv, const char* kf, double scale) {
  core::TriangleMesh m;
  const json& v = sized_array(r, kv, 0);
  const json& f = sized_array(r, kf, 0);
  for (std::size_t i = 0; i < v.size(); ++i)
    m.vertices.push_back(scale * vec3(v[i], str_cat(kv, "[", i, "]")));
  const int nv = static_cast<int>(m.vertices.size());
  for (std::size_t i = 0; i < f.size(); ++i) {
    const std::string w = str_cat(kf, "[", i, "]");
    if (!f[i].is_array() || f[i].size() != 3) bad(str_cat(w, " is not a triangle"));
    m.faces.push_back(
        {index(f[i][0], w, nv, "vertex"), index(f[i][1], w, nv, "vertex"), index(f[i][2], w, nv, "vertex")});
  }
  return m;
}

}  // namespace

core::Design import_reference(const json& r, const std::string& name) {
  if (!r.is_object()) bad("the file is not a JSON object (expected the reference design dict)");
  const double D = scalar(r, "bbox_diagonal");
  if (!(D > 0)) bad("\"bbox_diagonal\" must be > 0 mm");

  const json& verts = sized_array(r, "vertices", 0);
  const std::size_t nv = verts.size();
  if (nv == 0) bad("\"vertices\" is empty");
  const json& edges = sized_array(r, "edges", 0);
  const std::size_t ne = edges.size();
  if (ne == 0) bad("\"edges\" is empty");
  const json& vlabels = sized_array(r, "v_labels", nv);
  const json& elabels = sized_array(r, "e_labels", ne);
  const json& is_rigid = sized_array(r, "is_rigid", nv);
  const json& alphas = sized_array(r, "alphas", nv);
  const json& bis = sized_array(r, "ghost_bisectors", nv);
  const json& nrm = sized_array(r, "ghost_normals", nv);
  const json& aseg = sized_array(r, "A_segments", nv);
  const json& bseg = sized_array(r, "B_segments", nv);
  const json& aoff = sized_array(r, "midpoint_offsets_A", nv);
  const json& boff = sized_array(r, "midpoint_offsets_B", nv);
  const json& snrm = sized_array(r, "segment_normals", ne);
  const json& uid = sized_array(r, "uid", nv);
  const json& base_f = sized_array(r, "base_mesh_f", 0);
  const std::size_t nu = base_f.size();
  if (nu == 0) bad("\"base_mesh_f\" is empty (no umbrellas)");
  const json& flips = sized_array(r, "flip_bits", nu);
  const json& sigma = sized_array(r, "scale_factors", nu);
  const json& corr = sized_array(r, "correspondence", nv);
  const json& pcorr = sized_array(r, "plate_correspondence", nu);
  const json* bcorr =
      r.contains("boundary_correspondence") ? &sized_array(r, "boundary_correspondence", nu) : nullptr;

  core::Design d;
  d.name = name;
  d.source = {"reference-import", name, D};
  auto& p = d.params;
  p.thickness = D * scalar(r, "thickness");
  p.width = D * scalar(r, "width");
  p.plate_edge = D * scalar(r, "plate_edge_length");
  p.arm_plate_edge_offset = D * scalar(r, "arm_plate_edge_offset");
  p.arm_joint_offset = D * scalar(r, "arm_joint_offset");
  p.margin = r.contains("margin_length") ? D * scalar(r, "margin_length") : 0.0;
  p.target_spacing_factor = scalar(r, "target_spacing_factor");
  p.min_height = p.plate_edge * 32.0 / 30.0;  // method-notes §3.4
  if (!(p.thickness > 0 && p.width > 0 && p.plate_edge > 0))
    bad("thickness, width and plate_edge_length must be > 0");
  // Materials of the authors' release (method-notes §1.6): arms polypropylene, plate rods 10x stiffer.
  d.materials = {{"arm-polypropylene", 1400.0, 0.35, 905.0}, {"plate-stiff", 14000.0, 0.35, 1180.0}};

  const int inv = static_cast<int>(nv), ine = static_cast<int>(ne), inu = static_cast<int>(nu);
  d.segments.resize(ne);
  for (std::size_t s = 0; s < ne; ++s) {
    const std::string w = str_cat("edges[", s, "]");
    if (!edges[s].is_array() || edges[s].size() != 2) bad(str_cat(w, " is not a pair of joint indices"));
    auto& seg = d.segments[s];
    seg.joints = {index(edges[s][0], w, inv, "joint"), index(edges[s][1], w, inv, "joint")};
    if (seg.joints[0] == seg.joints[1]) bad(str_cat(w, " joins joint ", seg.joints[0], " to itself"));
    if (!elabels[s].is_string()) bad(str_cat("e_labels[", s, "] is not a string"));
    seg.label = elabels[s].get<std::string>();
    if (seg.label.rfind("P", 0) == 0)
      seg.kind = core::SegmentKind::Plate;
    else if (seg.label == "TA" || seg.label == "ANB")
      seg.kind = core::SegmentKind::Arm;
    else
      bad(str_cat("e_labels[", s, "] = \"", seg.label, "\" is not a known segment label (PT, PB, TA, ANB)"));
    seg.normal = vec3(snrm[s], str_cat("segment_normals[", s, "]"));
    if (std::abs(seg.normal.norm() - 1) > 1e-6) bad(str_cat("segment_normals[", s, "] is not a unit vector"));
    seg.width = p.width;
    seg.thickness = p.thickness;
    seg.material = seg.kind == core::SegmentKind::Arm ? 0 : 1;
  }

  d.joints.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    auto& jt = d.joints[i];
    const std::string w = str_cat("joint ", i);
    if (!vlabels[i].is_string()) bad(str_cat("v_labels[", i, "] is not a string"));
    jt.label = vlabels[i].get<std::string>();
    jt.position = D * vec3(verts[i], str_cat("vertices[", i, "]"));
    jt.frame.b = vec3(bis[i], str_cat("ghost_bisectors[", i, "]"));
    jt.frame.n = vec3(nrm[i], str_cat("ghost_normals[", i, "]"));
    if (std::abs(jt.frame.b.norm() - 1) > 1e-6 || std::abs(jt.frame.n.norm() - 1) > 1e-6)
      bad(str_cat("ghost_bisectors/ghost_normals[", i, "] is not a unit vector"));
    jt.alpha = number(alphas[i], str_cat("alphas[", i, "]"));
    jt.umbrellas = uid_list(uid[i], str_cat("uid[", i, "]"), inu);
    auto leaf = [&](const json& segs, const json& offs, const char* which) {
      std::vector<core::LeafAttachment> out;
      const std::string ws = str_cat(which, "_segments[", i, "]");
      if (!segs.is_array() || !offs.is_array() || segs.size() != offs.size())
        bad(str_cat(ws, " and midpoint_offsets_", which, "[", i, "] differ in length"));
      for (std::size_t k = 0; k < segs.size(); ++k) {
        const int s = index(segs[k], ws, ine, "segment");
        const auto& seg = d.segments[s];
        if (seg.joints[0] != static_cast<int>(i) && seg.joints[1] != static_cast<int>(i))
          bad(str_cat(ws, " lists segment ", s, ", whose edge joins joints ", seg.joints[0], " and ",
                      seg.joints[1]));
        out.push_back({s, D * vec3(offs[k], str_cat("midpoint_offsets_", which, "[", i, "][", k, "]"))});
      }
      return out;
    };
    jt.leaf_a = leaf(aseg[i], aoff[i], "A");
    jt.leaf_b = leaf(bseg[i], boff[i], "B");
    if (!is_rigid[i].is_boolean()) bad(str_cat("is_rigid[", i, "] is not true/false"));
    const bool rigid = is_rigid[i].get<bool>();
    const char c = jt.label.empty() ? '?' : jt.label[0];
    if (c == 'O') {
      jt.kind = core::JointKind::PlateCenter;
    } else if (c == 'P') {
      jt.kind = (jt.leaf_a.empty() || jt.leaf_b.empty()) ? core::JointKind::PlateEdgeRigid
                                                         : core::JointKind::TJoint;
      // Only a hinge has angle bounds (a rigid joint's stay {0, 0}, as the design file stores them).
      if (jt.kind == core::JointKind::TJoint) jt.bounds = {0.0, M_PI / 2};
    } else if (c == 'A') {
      jt.kind = core::JointKind::XJoint;
      jt.bounds = {0.0, M_PI};
      jt.boundary = jt.valence() == 2;
    } else {
      bad(str_cat("v_labels[", i, "] = \"", jt.label, "\" is not a known joint label (OT, OB, PT, PB, AAM)"));
    }
    if (rigid != (jt.kind == core::JointKind::PlateCenter))
      bad(str_cat(w, ": is_rigid = ", rigid ? "true" : "false", " disagrees with its label ", jt.label));
    if (jt.kind == core::JointKind::PlateEdgeRigid) {
      // A plate edge without an arm: everything on leaf A, as a rigid joint expects.
      for (auto& a : jt.leaf_b) jt.leaf_a.push_back(a);
      jt.leaf_b.clear();
    }
    if (!corr[i].is_null() && jt.kind == core::JointKind::XJoint)
      jt.target = D * vec3(corr[i], str_cat("correspondence[", i, "]"));
  }

  // Umbrellas: face index of the footprint grid = umbrella id (method-notes §1.2).
  d.umbrellas.resize(nu);
  for (auto& u : d.umbrellas) u.top_joint = u.bottom_joint = -1;
  for (std::size_t i = 0; i < nv; ++i) {
    const auto& jt = d.joints[i];
    if (jt.kind != core::JointKind::PlateCenter) continue;
    if (jt.umbrellas.size() != 1)
      bad(str_cat("uid[", i, "]: a plate centre must belong to exactly one umbrella"));
    auto& u = d.umbrellas[jt.umbrellas[0]];
    int& slot = jt.label == "OT" ? u.top_joint : u.bottom_joint;
    if (slot != -1)
      bad(str_cat("umbrella ", jt.umbrellas[0], " has two ", jt.label, " plate centres (joints ", slot,
                  " and ", i, ")"));
    slot = static_cast<int>(i);
  }
  for (std::size_t u = 0; u < nu; ++u) {
    auto& um = d.umbrellas[u];
    if (um.top_joint < 0 || um.bottom_joint < 0)
      bad(str_cat("umbrella ", u, " lacks a top (OT) or bottom (OB) plate centre"));
    const core::RestHeights h = core::measured_heights(d, static_cast<int>(u));
    um.top_height = h.top;
    um.bottom_height = h.bottom;
    if (!(h.top > 0 && h.bottom > 0))
      bad(str_cat("umbrella ", u, ": plate centres are not above/below the X-joint plane"));
    um.scale_factor = number(sigma[u], str_cat("scale_factors[", u, "]"));
    if (!flips[u].is_boolean() && !flips[u].is_number_integer())
      bad(str_cat("flip_bits[", u, "] is not a bit"));
    um.flip = flips[u].is_boolean() ? flips[u].get<bool>() : flips[u].get<int>() != 0;
    um.plate_target = D * vec3(pcorr[u], str_cat("plate_correspondence[", u, "]"));
    if (bcorr && !(*bcorr)[u].is_null())
      um.boundary_target = D * vec3((*bcorr)[u], str_cat("boundary_correspondence[", u, "]"));
  }
  // Pivots (milled hinges) show as non-zero T-joint arm offsets (method-notes §1.5).
  p.pivots = false;
  for (const auto& jt : d.joints)
    if (jt.kind == core::JointKind::TJoint)
      for (const auto& a : jt.leaf_b)
        if (a.offset.norm() > 1e-9 * D) p.pivots = true;

  d.target = mesh(r, "target_v", "target_f", D);
  if (d.target.empty()) bad("the target surface (target_v, target_f) is empty");
  d.footprint = mesh(r, "base_mesh_v", "base_mesh_f", D);
  try {
    core::validate(d);
  } catch (const InvalidInput& e) {
    bad(str_cat("inconsistent reference design: ", e.what()));
  }
  return d;
}

namespace {

/// A bare NaN / Infinity / -Infinity word outside strings, and the top-level key it sits under.
struct NonFiniteLiteral {
  std::size_t byte = std::string::npos;  ///< offset of the word in the (inflated) text
  std::string word, key;
};

// Python's json.dump writes non-finite floats as the bare words NaN, Infinity and -Infinity, which
// are not JSON, so the parser only says "invalid literal". Scanning for them lets the message say
// what is really wrong with the file and under which key.
NonFiniteLiteral find_non_finite_literal(const std::string& text) {
  int depth = 0;
  bool in_string = false;
  std::string string_value, last_string;
  NonFiniteLiteral found;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
        last_string = string_value;
      } else {
        string_value += c;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
      string_value.clear();
    } else if (c == '{' || c == '[') {
      ++depth;
    } else if (c == '}' || c == ']') {
      --depth;
    } else if (c == ':' && depth == 1) {
      found.key = last_string;
    } else if (text.compare(i, 3, "NaN") == 0 || text.compare(i, 8, "Infinity") == 0) {
      const bool negative = i > 0 && text[i - 1] == '-';
      found.byte = negative ? i - 1 : i;
      found.word = (negative ? "-" : "") + text.substr(i, c == 'N' ? 3 : 8);
      return found;
    }
  }
  return {};
}

}  // namespace

core::Design import_reference_file(const std::string& path) {
  const std::string bytes = core::read_file_maybe_gzip(path);
  json r;
  try {
    r = core::parse_json_text(bytes, path);
  } catch (const json::parse_error& e) {
    const NonFiniteLiteral nf = find_non_finite_literal(bytes);
    if (nf.byte != std::string::npos)
      throw InvalidInput(str_cat(path, ": the file contains a non-finite number (", nf.word, ")",
                                 nf.key.empty() ? std::string() : str_cat(" in \"", nf.key, "\""),
                                 " at byte ", nf.byte, "; a reference design must hold finite numbers only"));
    throw InvalidInput(str_cat(path, ": not valid JSON (", e.what(), ")"));
  }
  const std::string name = std::filesystem::path(path).filename().string();
  try {
    return import_reference(r, name);
  } catch (const InvalidInput& e) {
    throw InvalidInput(str_cat(path, ": ", e.what()));
  }
}

}  // namespace umbrella::design
