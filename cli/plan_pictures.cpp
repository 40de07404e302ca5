// Pictures of a plan's steps (plan_pictures.hpp).
#include "plan_pictures.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "umbrella/core/error.hpp"
#include "umbrella/io/raster.hpp"
#include "umbrella/io/stl_io.hpp"
#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::cli {
namespace {
namespace fs = std::filesystem;

const io::Rgb kSpacerIn{70, 110, 180};   // spacer in since an earlier step
const io::Rgb kSpacerNow{235, 120, 25};  // spacer goes in (or closes further) at this step
const io::Rgb kFree{205, 205, 205};      // no spacer yet
const io::Rgb kPost{60, 60, 60};         // temporary support post

// The umbrella each rod segment belongs to: a plate segment touches its umbrella's centre joint;
// an arm starts at a plate's corner. X-joints are shared and say nothing.
std::vector<int> segment_umbrellas(const core::Design& d) {
  std::map<int, int> joint_umbrella;
  for (std::size_t u = 0; u < d.umbrellas.size(); ++u) {
    joint_umbrella[d.umbrellas[u].top_joint] = static_cast<int>(u);
    joint_umbrella[d.umbrellas[u].bottom_joint] = static_cast<int>(u);
  }
  for (const auto& s : d.segments) {
    if (s.kind != core::SegmentKind::Plate) continue;
    for (int e = 0; e < 2; ++e) {
      const auto it = joint_umbrella.find(s.joints[e]);
      if (it != joint_umbrella.end()) joint_umbrella.emplace(s.joints[1 - e], it->second);
    }
  }
  std::vector<int> out;
  for (const auto& s : d.segments) {
    int u = -1;
    for (int j : s.joints)
      if (const auto it = joint_umbrella.find(j); it != joint_umbrella.end()) u = it->second;
    out.push_back(u);
  }
  return out;
}

// Fraction of the way each umbrella's plates have closed after each step (all of the scene's
// umbrellas in a step that lists none).
std::vector<std::map<int, double>> closure_after_steps(const simulate::DeploymentProcedure& p,
                                                       std::size_t umbrellas) {
  std::vector<std::map<int, double>> out;
  std::map<int, double> now;
  for (const auto& step : p.steps) {
    if (step.umbrellas.empty())
      for (std::size_t u = 0; u < umbrellas; ++u) now[static_cast<int>(u)] = 1;
    for (const auto& [u, f] : step.umbrellas) now[u] = std::max(now[u], f);
    out.push_back(now);
  }
  return out;
}

struct StepScene {
  core::TriangleMesh mesh;
  std::vector<io::Rgb> colors;
};

StepScene step_scene(const simulate::Model& m, const std::vector<int>& segment_umbrella,
                     const std::map<int, double>& before, const std::map<int, double>& after,
                     const core::TriangleMesh* posts) {
  StepScene s;
  s.mesh = simulate::deployed_mesh(m);
  // deployed_mesh writes four vertices per centreline vertex, segment after segment.
  const simulate::RodGeometry g = m.rod_geometry();
  for (std::size_t seg = 0; seg < g.vertices.size(); ++seg) {
    const int u = segment_umbrella[seg];
    const auto b = before.find(u), a = after.find(u);
    const double was = b == before.end() ? 0 : b->second, is = a == after.end() ? 0 : a->second;
    const io::Rgb c = is > was ? kSpacerNow : is > 0 ? kSpacerIn : kFree;
    s.colors.insert(s.colors.end(), 4 * g.vertices[seg].size(), c);
  }
  UMBRELLA_REQUIRE(s.colors.size() == s.mesh.vertices.size(), "step pictures: ", s.colors.size(),
                   " colours for ", s.mesh.vertices.size(), " vertices");
  if (posts && !posts->empty()) {
    io::append_mesh(s.mesh, *posts);
    s.colors.resize(s.mesh.vertices.size(), kPost);
  }
  return s;
}

std::string caption_of(const simulate::DeploymentStep& step, const simulate::StepOutcome& o, int number) {
  return str_cat("step ", number, ": ", step.label, o.converged ? "" : " (did not converge)",
                 "; deviation max ", std::round(10000 * o.deviation.max_rel) / 100, " %");
}

}  // namespace

std::string step_picture_legend() {
  return "blue: spacer in since an earlier step; orange: spacer in (or plates closed further) at this step; "
         "grey: no spacer yet; dark: temporary support posts";
}

std::vector<int> pictured_steps(int step_count, int max_pictures) {
  UMBRELLA_REQUIRE(max_pictures >= 1, "step pictures: max_pictures must be >= 1");
  std::vector<int> out;
  const int every = std::max(1, (step_count + max_pictures - 1) / max_pictures);
  for (int k = 1; k <= step_count; ++k)
    if (k % every == 0 || k == step_count || every == 1) out.push_back(k);
  return out;
}

std::vector<StepPicture> write_step_pictures(const simulate::DeploymentPlan& plan, const core::Design& design,
                                             const simulate::ModelOptions& model,
                                             const core::TriangleMesh& posts, const std::string& dir) {
  const auto& steps = plan.procedure.steps;
  const int simulated = static_cast<int>(std::min(steps.size(), plan.outcome.steps.size()));
  const std::vector<int> segment_umbrella = segment_umbrellas(design);
  const auto closure = closure_after_steps(plan.procedure, design.umbrellas.size());
  simulate::Model m(design, model);
  std::vector<std::pair<int, StepScene>> scenes;
  std::vector<core::Vec3> frame;
  for (int k : pictured_steps(static_cast<int>(steps.size()))) {
    if (k > simulated || plan.outcome.steps[k - 1].state.x.size() == 0) continue;
    m.set_state(plan.outcome.steps[k - 1].state);
    const std::map<int, double> before = k > 1 ? closure[k - 2] : std::map<int, double>{};
    StepScene s = step_scene(m, segment_umbrella, before, closure[k - 1],
                             steps[k - 1].supports.empty() ? nullptr : &posts);
    frame.insert(frame.end(), s.mesh.vertices.begin(), s.mesh.vertices.end());
    scenes.emplace_back(k, std::move(s));
  }
  // One frame for the whole sequence: the corners of the union of the pictured meshes.
  core::BoundingBox box;
  for (const auto& v : frame) box.extend(v);
  io::RenderOptions ro;
  ro.width_px = 480;
  ro.height_px = 320;
  if (!frame.empty())
    for (int c = 0; c < 8; ++c)
      ro.frame_points.emplace_back(c & 1 ? box.hi.x() : box.lo.x(), c & 2 ? box.hi.y() : box.lo.y(),
                                   c & 4 ? box.hi.z() : box.lo.z());
  std::vector<StepPicture> out;
  // Step 0: the flat assembly the builder starts from, bowed by hand when the plan says so; its
  // own frame (it lies in the rest state's, far from the target's).
  if (plan.outcome.start.x.size() > 0) {
    m.set_state(plan.outcome.start);
    const StepScene flat = step_scene(m, segment_umbrella, {}, {}, nullptr);
    io::RenderOptions r0 = ro;
    r0.frame_points.clear();
    const double bow =
        plan.procedure.bow.any() && plan.supports.empty() ? plan.procedure.bow.amplitude_mm : 0;
    StepPicture pic{0, "step-00.png",
                    bow > 0 ? str_cat("step 0: the flat assembly, bowed by hand the target's way (at most ",
                                      std::round(10 * bow) / 10, " mm at a joint)")
                            : std::string("step 0: the flat assembly")};
    io::write_png((fs::path(dir) / pic.file).string(), io::render_mesh(flat.mesh, flat.colors, r0));
    out.push_back(std::move(pic));
  }
  for (const auto& [k, s] : scenes) {
    StepPicture pic{k, str_cat("step-", k < 10 ? "0" : "", k, ".png"),
                    caption_of(steps[k - 1], plan.outcome.steps[k - 1], k)};
    io::write_png((fs::path(dir) / pic.file).string(), io::render_mesh(s.mesh, s.colors, ro));
    out.push_back(std::move(pic));
  }
  return out;
}

}  // namespace umbrella::cli
