#include "umbrella/simulate/deployed_state.hpp"

#include "umbrella/core/design_json.hpp"

namespace umbrella::simulate {
using nlohmann::json;

namespace {
json vec(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }
json deviation_json(const Deviation& d) {
  return {{"max_rel", d.max_rel}, {"mean_rel", d.mean_rel}, {"bbox_diagonal", d.bbox_diagonal_mm},
          {"max_mm", d.max_rel * d.bbox_diagonal_mm}, {"mean_mm", d.mean_rel * d.bbox_diagonal_mm}};
}
}  // namespace

json deployed_state_to_json(const Model& m) {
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
  for (std::size_t j = 0; j < m.joints().size(); ++j) normals.push_back(vec(m.joint_normal(static_cast<int>(j))));
  return {{"format", "umbrella-fab/deployed"},
          {"version", 1},
          {"units", "mm"},
          {"edges_per_segment", m.options().edges_per_segment},
          {"joints", joints},
          {"joint_normals", normals},
          {"joint_angles", [&] {
             json a = json::array();
             for (std::size_t j = 0; j < m.joints().size(); ++j) a.push_back(m.joint_angle(static_cast<int>(j)));
             return a;
           }()},
          {"midsurface_points", mid},
          {"segments", segs},
          {"design", core::design_to_json(m.design())}};
}

json deployment_report_to_json(const DeploymentReport& r) {
  json energy = json::object();
  double total = 0;
  for (const auto& [name, e] : r.energies) {
    energy[name] = e;
    total += e;
  }
  energy["total"] = total;
  json rounds = json::array();
  for (const auto& n : r.rounds)
    rounds.push_back({{"converged", n.converged}, {"iterations", n.iterations}, {"gradient_norm", n.gradient_norm},
                      {"reason", n.reason}, {"indefinite_iterations", n.indefinite_iterations},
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
          {"energy", energy},
          {"gradient_norm", r.gradient_norm},
          {"rounds", rounds},
          {"deviation", deviation_json(r.deviation)},
          {"deviation_with_attraction", deviation_json(r.deviation_before_check)}};
}

}  // namespace umbrella::simulate
