#include "umbrella/simulate/deployed_state.hpp"

#include <algorithm>

#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::simulate {
using nlohmann::json;

namespace {
json vec(const Vec3& v) {
  return json::array({v.x(), v.y(), v.z()});
}

// The scene as a deployed state records it: the model's resolution, and the spacing factor
// written out (not "the design's"), so that the record still holds when the design changes.
json recorded_scene(const Model& m, const DeploymentOptions& scene) {
  Scene s;
  s.options = scene;
  s.options.model = m.options();
  const double design_factor = m.design().params.target_spacing_factor;
  if (s.options.spacing_factor <= 0 && design_factor >= 1 && design_factor <= 100)
    s.options.spacing_factor = design_factor;
  return scene_to_json(s);
}
}  // namespace

json deviation_to_json(const Deviation& d) {
  return {{"max_rel", d.max_rel},
          {"mean_rel", d.mean_rel},
          {"bbox_diagonal", d.bbox_diagonal_mm},
          {"max_mm", d.max_rel * d.bbox_diagonal_mm},
          {"mean_mm", d.mean_rel * d.bbox_diagonal_mm}};
}

json deployed_state_to_json(const Model& m, const DeploymentOptions& scene) {
  const double D = m.length_scale();
  json joints = json::array(), mid = json::array(), segs = json::array(), normals = json::array();
  for (const auto& p : joint_positions_mm(m)) joints.push_back(vec(p));
  for (const auto& q : midsurface_query_points(m)) mid.push_back(vec(D * query_position(m, q)));
  const RodGeometry g = m.rod_geometry();
  for (const auto& poly : g.vertices) {
    json pl = json::array();
    for (const auto& p : poly) pl.push_back(vec(D * p));
    segs.push_back(pl);
  }
  for (std::size_t j = 0; j < m.joints().size(); ++j)
    normals.push_back(vec(m.joint_normal(static_cast<int>(j))));
  json out = {{"format", "umbrella-fab/deployed"},
              {"version", 1},
              {"units", "mm"},
              {"edges_per_segment", m.options().edges_per_segment},
              {"joints", joints},
              {"joint_normals", normals},
              {"joint_angles",
               [&] {
                 json a = json::array();
                 for (std::size_t j = 0; j < m.joints().size(); ++j)
                   a.push_back(m.joint_angle(static_cast<int>(j)));
                 return a;
               }()},
              {"midsurface_points", mid},
              {"state",
               [&] {
                 const ModelState st = m.state();
                 json frames = json::array(), tangents = json::array(), directors = json::array();
                 for (const auto& F : st.joint_frames)
                   frames.push_back({vec(F.col(0)), vec(F.col(1)), vec(F.col(2))});
                 for (std::size_t i = 0; i < st.ref_tangents.size(); ++i) {
                   json t = json::array(), d = json::array();
                   for (const auto& v : st.ref_tangents[i]) t.push_back(vec(v));
                   for (const auto& v : st.ref_directors[i]) d.push_back(vec(v));
                   tangents.push_back(t);
                   directors.push_back(d);
                 }
                 return json{{"x", std::vector<double>(st.x.data(), st.x.data() + st.x.size())},
                             {"joint_frames", frames},
                             {"ref_tangents", tangents},
                             {"ref_directors", directors}};
               }()},
              {"segments", segs},
              {"scene", recorded_scene(m, scene)},
              {"design", core::design_to_json(m.design())}};
  if (m.options().plate_stiffness_ratio > 0) out["plate_stiffness_ratio"] = m.options().plate_stiffness_ratio;
  return out;
}

core::TriangleMesh deployed_mesh(const Model& m) {
  core::TriangleMesh mesh;
  const double D = m.length_scale();
  const RodGeometry g = m.rod_geometry();
  for (std::size_t s = 0; s < g.vertices.size(); ++s) {
    const auto& V = g.vertices[s];
    const int n = static_cast<int>(V.size()) - 1;
    const double hw = 0.5 * m.design().segments[s].width, ht = 0.5 * m.design().segments[s].thickness;
    const int base = static_cast<int>(mesh.vertices.size());
    for (int v = 0; v <= n; ++v) {
      // Cross-section frame at a vertex: the adjacent edges' directors, averaged.
      const int a = std::max(0, v - 1), b = std::min(n - 1, v);
      Vec3 d1 = (g.d1[s][a] + g.d1[s][b]).normalized();
      Vec3 d2 = (g.d2[s][a] + g.d2[s][b]).normalized();
      const Vec3 c = D * V[v];
      for (const auto& [u, w] : {std::pair{-1, -1}, std::pair{1, -1}, std::pair{1, 1}, std::pair{-1, 1}})
        mesh.vertices.push_back(c + u * hw * d1 + w * ht * d2);
    }
    for (int v = 0; v < n; ++v)
      for (int k = 0; k < 4; ++k) {
        const int i0 = base + 4 * v + k, i1 = base + 4 * v + (k + 1) % 4;
        const int j0 = i0 + 4, j1 = i1 + 4;
        mesh.faces.push_back({i0, i1, j1});
        mesh.faces.push_back({i0, j1, j0});
      }
    const int e = base + 4 * n;
    mesh.faces.push_back({base, base + 2, base + 1});
    mesh.faces.push_back({base, base + 3, base + 2});
    mesh.faces.push_back({e, e + 1, e + 2});
    mesh.faces.push_back({e, e + 2, e + 3});
  }
  return mesh;
}

namespace {
Vec3 vec3(const json& v, const char* what) {
  if (!v.is_array() || v.size() != 3)
    throw InvalidInput(str_cat("deployed state: ", what, " is not a 3-vector"));
  return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}

DeployedState parse_deployed_state(const json& j) {
  if (!j.is_object() || j.value("format", "") != "umbrella-fab/deployed")
    throw InvalidInput("not a deployed-state file (expected \"format\": \"umbrella-fab/deployed\")");
  for (const char* k : {"design", "state", "edges_per_segment"})
    if (!j.contains(k)) throw InvalidInput(str_cat("deployed state: missing key \"", k, "\""));
  DeployedState out;
  out.design = core::design_from_json(j["design"]);
  out.options.edges_per_segment = j["edges_per_segment"].get<int>();
  if (j.contains("plate_stiffness_ratio"))
    out.options.plate_stiffness_ratio = j["plate_stiffness_ratio"].get<double>();
  if (j.contains("scene")) {
    try {
      out.scene = scene_from_json(j["scene"]);
    } catch (const InvalidInput& e) {
      throw InvalidInput(str_cat("deployed state: ", e.what()));
    }
    out.scene_recorded = true;
  }
  out.scene.options.model = out.options;
  const json& s = j["state"];
  for (const char* k : {"x", "joint_frames", "ref_tangents", "ref_directors"})
    if (!s.contains(k)) throw InvalidInput(str_cat("deployed state: missing key \"state.", k, "\""));
  const auto x = s["x"].get<std::vector<double>>();
  out.state.x = Eigen::Map<const VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
  for (const auto& F : s["joint_frames"]) {
    Eigen::Matrix3d M;
    for (int c = 0; c < 3; ++c) M.col(c) = vec3(F.at(c), "joint frame");
    out.state.joint_frames.push_back(M);
  }
  for (const char* k : {"ref_tangents", "ref_directors"}) {
    auto& dst = std::string(k) == "ref_tangents" ? out.state.ref_tangents : out.state.ref_directors;
    for (const auto& seg : s[k]) {
      std::vector<Vec3> v;
      for (const auto& e : seg) v.push_back(vec3(e, k));
      dst.push_back(v);
    }
  }
  return out;
}
}  // namespace

DeployedState deployed_state_from_json(const json& j) {
  try {
    return parse_deployed_state(j);
  } catch (const json::exception& e) {  // a value of the wrong type: the file's fault, not ours
    throw InvalidInput(str_cat("deployed state: ", e.what()));
  }
}

json deployment_report_to_json(const DeploymentReport& r) {
  json energy = json::object();
  double total = 0;
  for (const auto& [name, e] : r.energies) {
    energy[name] = e;
    total += e;
  }
  energy["total"] = total;
  json counts = json::object();
  for (std::size_t i = 0; i < r.terms.size() && i < r.term_counts.size(); ++i)
    counts[r.terms[i]] = r.term_counts[i];
  json rounds = json::array();
  for (const auto& n : r.rounds)
    rounds.push_back({{"converged", n.converged},
                      {"iterations", n.iterations},
                      {"gradient_norm", n.gradient_norm},
                      {"reason", n.reason},
                      {"indefinite_iterations", n.indefinite_iterations},
                      {"time_s", n.time_total_s}});
  return {{"units", "mm"},
          {"energy_units", "MPa * (model length unit)^3; model length unit = rest bbox diagonal"},
          {"converged", r.converged},
          {"reason", r.reason},
          {"newton_iterations", r.newton_iterations},
          {"wall_time_s", r.wall_time_s},
          {"assembly_time_s", r.assembly_s},
          {"factorization_time_s", r.factorization_s},
          {"dofs", r.dofs},
          {"free_dofs", r.free_dofs},
          {"terms", r.terms},
          {"term_counts", counts},
          {"pinned_joints", r.pinned_joints},
          {"energy", energy},
          {"gradient_norm", r.gradient_norm},
          {"rounds", rounds},
          {"deviation", deviation_to_json(r.deviation)},
          {"deviation_with_attraction", deviation_to_json(r.deviation_before_check)}};
}

json stiffness_modes_to_json(const StiffnessModes& modes) {
  return {{"eigenvalues", modes.eigenvalues},
          {"rigid", modes.rigid},
          {"rigid_share", modes.rigid_share},
          {"rigid_modes", modes.rigid_modes},
          {"nonrigid_modes", modes.nonrigid_modes},
          {"lowest_nontrivial", modes.lowest_nontrivial},
          {"note",
           "generalised eigenvalues of the Hessian (attraction omitted) w.r.t. the consistent mass matrix, "
           "model units; a mode is a rigid motion when more than half of its mass norm lies in the span of "
           "the six rigid motions (rigid_share)"}};
}

json plate_forces_to_json(const std::vector<PlateForce>& forces) {
  json plates = json::array();
  int tensile = 0;
  double min_comp = forces.empty() ? 0.0 : 1e300;
  for (const auto& f : forces) {
    plates.push_back({{"umbrella", f.umbrella},
                      {"plate", f.top ? "top" : "bottom"},
                      {"compressive_force", f.compressive_n},
                      {"tangential_force", f.tangential_n},
                      {"torque", f.torque_nmm}});
    if (f.separation_n > 0) ++tensile;
    min_comp = std::min(min_comp, f.compressive_n);
  }
  return {{"tensile_count", tensile}, {"min_compressive_force", min_comp}, {"per_plate", plates}};
}

}  // namespace umbrella::simulate
