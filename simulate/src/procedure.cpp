// Deployment procedures simulated from rest (see procedure.hpp).
#include "umbrella/simulate/procedure.hpp"

#include <spdlog/spdlog.h>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>

#include "umbrella/core/error.hpp"

namespace umbrella::simulate {
namespace {

double scene_spacing_factor(const core::Design& d, const DeploymentOptions& scene) {
  return scene.spacing_factor > 0 ? scene.spacing_factor : d.params.target_spacing_factor;
}

// s/t of umbrella u when its plates have gone `fraction` of the way from their rest separation
// (H_t + H_b) to the scene's target one: the staged deployment's interpolation (paper §4, mode i).
double partial_spacing_factor(const core::Design& d, const DeploymentOptions& scene, int u, double fraction) {
  const double rest = d.umbrellas[u].top_height + d.umbrellas[u].bottom_height;
  const double target = scene_spacing_factor(d, scene) * d.params.thickness;
  return ((1 - fraction) * rest + fraction * target) / d.params.thickness;
}

// `first`: the step that starts from the rest state (bowed or not: `from_rest` says whether
// deploy() sets the symmetry-break angles itself).
DeploymentOptions step_scene(const core::Design& d, const DeploymentOptions& scene,
                             const DeploymentStep& step, bool first, bool from_rest) {
  DeploymentOptions o = scene;
  o.mode = DeploymentMode::Direct;
  o.from_current_state = !from_rest;
  // A scene recorded by a re-solve from a state (one weight, e.g. the optimiser's release) says
  // nothing about the way from rest: the actuators get the continuation of a deployment.
  if (o.weights.size() == 1) o.weights = DeploymentOptions{}.weights;
  // Without the attraction every step is a release of sorts (the structure finds its own way
  // along its soft modes; removing supports is one): the release's curvilinear search and budget.
  if (!step.guided) {
    o.newton.curvilinear_shift = scene.release_curvilinear_shift;
    if (scene.release_max_iterations > 0)
      o.newton.max_iterations = std::max(o.newton.max_iterations, scene.release_max_iterations);
  }
  // After the first step the actuators already on are at full weight: the others join at once.
  if (!first) o.weights = {1.0};
  o.attraction = step.guided ? scene.attraction : 0.0;
  o.final_check = step.guided;
  o.place_on_target = false;  // steps stay where the pin or the supports hold them
  o.supports = step.supports;
  o.actuated.clear();
  o.umbrella_spacing_factors.clear();
  if (!step.umbrellas.empty()) {
    for (const auto& [u, f] : step.umbrellas) {
      UMBRELLA_REQUIRE(u >= 0 && u < static_cast<int>(d.umbrellas.size()), "procedure: umbrella ", u,
                       " does not exist");
      UMBRELLA_REQUIRE(std::isfinite(f) && f > 0 && f <= 1, "procedure: umbrella ", u, ": fraction ", f,
                       " is not in (0, 1]");
      o.actuated.push_back(u);
      if (f < 1) o.umbrella_spacing_factors.emplace_back(u, partial_spacing_factor(d, scene, u, f));
    }
  } else {
    o.actuated = scene.actuated;
    o.umbrella_spacing_factors = scene.umbrella_spacing_factors;
  }
  return o;
}

// Deviation and energy of the model's shape placed on the target; the model is left as it was.
StepOutcome measure_placed(Model& m, const DeploymentOptions& scene, const TargetSurface& target_mm) {
  StepOutcome s;
  const ModelState kept = m.state();
  place_on_target(m, scene);
  s.deviation = measure_deviation(m, target_mm);
  s.elastic_energy_nmm = m.elastic_energy() * std::pow(m.length_scale(), 3);
  s.state = m.state();
  m.set_state(kept);
  return s;
}

// Moves every position variable (joints and interior rod vertices) by the bow's z.
void apply_bow(Model& m, const InitialBow& bow) {
  VectorXd x = m.x();
  const double D = m.length_scale();
  auto lift = [&](int dof) {
    const double px = D * x[dof] - bow.centre.x(), py = D * x[dof + 1] - bow.centre.y();
    x[dof + 2] += (bow.a_xx * px * px + bow.a_xy * px * py + bow.a_yy * py * py) / D;
  };
  for (const auto& js : m.joints()) lift(js.dof);
  for (const auto& st : m.segments())
    for (int v = 0; v < st.edges - 3; ++v) lift(st.dof + 3 * v);
  m.set_x(x);
}

}  // namespace

std::vector<int> scene_umbrellas(const core::Design& d, const DeploymentOptions& scene) {
  if (!scene.actuated.empty()) return scene.actuated;
  std::vector<int> all(d.umbrellas.size());
  std::iota(all.begin(), all.end(), 0);
  return all;
}

InitialBow bow_towards(const Model& reference, double amplitude) {
  const core::Design& d = reference.design();
  std::vector<Vec3> rest;
  for (const auto& j : d.joints) rest.push_back(j.position);
  const std::vector<Vec3> deployed = joint_positions_mm(reference);
  const auto [R, t] = rigid_alignment(deployed, rest);
  InitialBow bow;
  for (const Vec3& p : rest) bow.centre += p;
  bow.centre /= static_cast<double>(rest.size());
  // Least squares h ≈ c0 + c1 x + c2 y + a_xx x² + a_xy x y + a_yy y²; the affine part is a
  // rigid motion and dropped.
  Eigen::MatrixXd A(rest.size(), 6);
  Eigen::VectorXd h(rest.size());
  for (std::size_t j = 0; j < rest.size(); ++j) {
    const double x = rest[j].x() - bow.centre.x(), y = rest[j].y() - bow.centre.y();
    A.row(j) << 1, x, y, x * x, x * y, y * y;
    h[j] = (R * deployed[j] + t).z() - rest[j].z();
  }
  const Eigen::VectorXd c = A.colPivHouseholderQr().solve(h);
  double largest = 0;
  for (std::size_t j = 0; j < rest.size(); ++j)
    largest = std::max(largest, std::abs(A.row(j).tail<3>().dot(c.tail<3>())));
  if (!(largest > 0)) return bow;  // a flat target: nothing to bow
  bow.amplitude_mm = amplitude * TargetSurface(d.target).bbox_diagonal();
  const double k = bow.amplitude_mm / largest;
  bow.a_xx = k * c[3], bow.a_xy = k * c[4], bow.a_yy = k * c[5];
  return bow;
}

void place_on_target(Model& m, const DeploymentOptions& scene) {
  core::TriangleMesh t = m.design().target;
  for (auto& v : t.vertices) v /= m.length_scale();
  auto target = std::make_shared<TargetSurface>(t);
  // First by the correspondences (the final check's placement: a unique Kabsch fit, whatever
  // state a procedure left the structure in), then refined towards the closest points with the
  // optimiser's fitter weights (jp = 0.1, method-notes §3.2): the shape's best fit. States
  // are compared by their shape, not by where a procedure happened to leave them; the
  // correspondence placement alone can read 11.8 % where the best fit of the same shape reads
  // 3.1 % (the optimised reference saddle).
  for (double share : {scene.attraction_rest_share, 0.1}) {
    AttractionTerm attraction(m, target, AttractionSettings{1.0, share, 1.0});
    const auto [R, tr] = attraction.best_rigid_motion(m);
    m.apply_rigid_motion(R, tr);
  }
}

ProcedureOutcome simulate_procedure(const core::Design& d, const DeploymentOptions& scene,
                                    const DeploymentProcedure& p) {
  UMBRELLA_REQUIRE(!p.steps.empty(), "procedure \"", p.name, "\" has no steps");
  const auto t0 = std::chrono::steady_clock::now();
  ProcedureOutcome out;
  out.procedure = p.name;
  Model m(d, scene.model);
  const TargetSurface target_mm(d.target);
  const bool bowed = p.bow.any() && !p.steps.front().guided;
  if (bowed) {
    m.set_hinge_angles(scene.symmetry_break_angle);
    apply_bow(m, p.bow);
  }
  out.start = m.state();
  out.converged = true;
  for (std::size_t k = 0; k < p.steps.size(); ++k) {
    const DeploymentStep& step = p.steps[k];
    const DeploymentReport r = deploy(m, step_scene(d, scene, step, k == 0, k == 0 && !bowed));
    StepOutcome s = measure_placed(m, scene, target_mm);
    s.label = step.label;
    s.converged = r.converged;
    s.reason = r.reason;
    s.newton_iterations = r.newton_iterations;
    out.newton_iterations += r.newton_iterations;
    spdlog::debug("procedure {}: step {} ({}): {} iterations, {}", p.name, k + 1, step.label,
                  r.newton_iterations, r.reason);
    out.steps.push_back(std::move(s));
    if (!r.converged) {
      out.converged = false;
      out.reason = str_cat("step ", k + 1, " (", step.label, "): ", r.reason);
      break;
    }
  }
  if (out.converged) out.reason = "converged";
  place_on_target(m, scene);
  out.state = m.state();
  out.deviation = measure_deviation(m, target_mm);
  out.elastic_energy_nmm = m.elastic_energy() * std::pow(m.length_scale(), 3);
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::vector<DeploymentProcedure> standard_procedures(const core::Design& d, const DeploymentOptions& scene,
                                                     int stages) {
  UMBRELLA_REQUIRE(stages >= 1 && stages <= 100, "procedures: stages must lie in [1, 100]");
  const std::vector<int> all = scene_umbrellas(d, scene);
  auto fully = [](const std::vector<int>& us) {
    std::vector<std::pair<int, double>> v;
    for (int u : us) v.emplace_back(u, 1.0);
    return v;
  };
  std::vector<DeploymentProcedure> out;
  out.push_back({"all at once",
                 "every spacer inserted at once, nothing else holding the structure",
                 {DeploymentStep{"all spacers", fully(all), {}, false}},
                 {}});

  DeploymentProcedure staged{
      "staged",
      str_cat("all umbrellas closed together in ", stages, " equal increments of their plate separation"),
      {},
      {}};
  for (int k = 1; k <= stages; ++k) {
    DeploymentStep s;
    s.label = str_cat(k, "/", stages, " of the way");
    for (int u : all) s.umbrellas.emplace_back(u, static_cast<double>(k) / stages);
    staged.steps.push_back(std::move(s));
  }
  out.push_back(std::move(staged));

  // Three groups by the rest-state distance of each umbrella's centre from the centroid.
  std::vector<std::pair<double, int>> by_distance;
  Vec3 c = Vec3::Zero();
  for (int u : all) c += d.joints[d.umbrellas[u].bottom_joint].position;
  c /= std::max<std::size_t>(1, all.size());
  for (int u : all) by_distance.emplace_back((d.joints[d.umbrellas[u].bottom_joint].position - c).norm(), u);
  std::sort(by_distance.begin(), by_distance.end());
  const int groups = std::min<int>(3, static_cast<int>(all.size()));
  auto group_of = [&](std::size_t rank) { return static_cast<int>(rank * groups / by_distance.size()); };
  auto ordered = [&](bool centre_first) {
    DeploymentProcedure p;
    p.name = centre_first ? "centre out" : "boundary in";
    p.description = centre_first ? "spacers inserted in three rings, the innermost umbrellas first"
                                 : "spacers inserted in three rings, the outermost umbrellas first";
    std::vector<int> in;
    for (int g = 0; g < groups; ++g) {
      const int ring = centre_first ? g : groups - 1 - g;
      for (std::size_t r = 0; r < by_distance.size(); ++r)
        if (group_of(r) == ring) in.push_back(by_distance[r].second);
      p.steps.push_back(DeploymentStep{
          str_cat("ring ", g + 1, " of ", groups, " (", in.size(), " of ", all.size(), " umbrellas)"),
          fully(in),
          {},
          false});
    }
    return p;
  };
  if (groups > 1) {
    out.push_back(ordered(true));
    out.push_back(ordered(false));
  }
  out.push_back({"guided (simulation default)",
                 "the simulator's default: all actuators at once with the target attraction guiding, then "
                 "released (no builder has the attraction)",
                 {DeploymentStep{"guided deployment, released", {}, {}, true}},
                 {}});
  return out;
}

std::pair<Eigen::Matrix3d, Vec3> rigid_alignment(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  UMBRELLA_REQUIRE(a.size() == b.size() && !a.empty(), "alignment: the states have ", a.size(), " and ",
                   b.size(), " joints");
  Vec3 ca = Vec3::Zero(), cb = Vec3::Zero();
  for (std::size_t i = 0; i < a.size(); ++i) ca += a[i], cb += b[i];
  ca /= static_cast<double>(a.size());
  cb /= static_cast<double>(b.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < a.size(); ++i) cov += (b[i] - cb) * (a[i] - ca).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0)
    S(2, 2) = -1;  // a rotation, not a mirror
  const Eigen::Matrix3d R = svd.matrixU() * S * svd.matrixV().transpose();
  return {R, cb - R * ca};
}

double shape_distance(const std::vector<Vec3>& a, const std::vector<Vec3>& b, double diagonal) {
  const auto [R, t] = rigid_alignment(a, b);
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += (R * a[i] + t - b[i]).squaredNorm();
  return std::sqrt(sum / static_cast<double>(a.size())) / diagonal;
}

}  // namespace umbrella::simulate
