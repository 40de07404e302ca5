// report.html of a `run`: everything a designer checks before building, in one self-contained
// page (pictures embedded), made only from the files the stages wrote.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>

#include "motion_document.hpp"
#include "run.hpp"
#include "run_stages.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/io/html_report.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/raster.hpp"
#include "umbrella/simulate/analysis.hpp"
#include "umbrella/simulate/deployed_state.hpp"
#include "umbrella/simulate/target_surface.hpp"

namespace umbrella::cli::run {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

std::string num(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string pct(double rel) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", 100 * rel);
  return buf;
}

std::string read_text(const std::string& path) {
  return core::read_file_maybe_gzip(path);
}

// A deployed state seen as a designer sees it: the beams and plates, each vertex coloured by the
// deviation (mm) of the nearest midsurface sample of the paper's metric (X-joints and plate-centre
// midpoints; Fig. 10), so the colours show the same numbers as the table.
struct DeployedPicture {
  core::TriangleMesh mesh;
  std::vector<double> vertex_deviation_mm;
  simulate::Deviation deviation;
  std::vector<simulate::PlateForce> plates;
  std::vector<core::Vec3> midsurface;  ///< the samples of `deviation`, mm
};

// Index of the point of `pts` nearest to `q`.
std::size_t nearest(const std::vector<core::Vec3>& pts, const core::Vec3& q) {
  std::size_t best = 0;
  double best_d = 1e300;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double d = (pts[i] - q).squaredNorm();
    if (d < best_d) best_d = d, best = i;
  }
  return best;
}

DeployedPicture deployed_picture(const std::string& deployed_json) {
  const simulate::DeployedState ds = simulate::deployed_state_from_json(io::read_json(deployed_json));
  simulate::Model model(ds.design, ds.options);
  model.set_state(ds.state);
  DeployedPicture pic;
  pic.mesh = simulate::deployed_mesh(model);
  pic.plates = simulate::plate_forces(model);
  UMBRELLA_REQUIRE(!ds.design.target.empty(), deployed_json, ": the design has no target surface");
  const simulate::TargetSurface target(ds.design.target);
  pic.deviation = simulate::measure_deviation(model, target);
  const json j = io::read_json(deployed_json);
  std::vector<core::Vec3> mid;
  for (const auto& q : j.at("midsurface_points"))
    mid.emplace_back(q[0].get<double>(), q[1].get<double>(), q[2].get<double>());
  UMBRELLA_REQUIRE(mid.size() == pic.deviation.per_point_mm.size(), deployed_json, ": ", mid.size(),
                   " midsurface points but ", pic.deviation.per_point_mm.size(), " deviations");
  pic.vertex_deviation_mm.resize(pic.mesh.vertices.size());
  for (std::size_t v = 0; v < pic.mesh.vertices.size(); ++v)
    pic.vertex_deviation_mm[v] = pic.deviation.per_point_mm[nearest(mid, pic.mesh.vertices[v])];
  pic.midsurface = mid;
  return pic;
}

std::string render_png(const DeployedPicture& pic, double hi_mm, const std::string& file) {
  io::RenderOptions ro;
  const io::Image img =
      io::render_mesh(pic.mesh, io::colors_from_values(pic.vertex_deviation_mm, 0, hi_mm), ro);
  io::write_png(file, img);
  return io::encode_png(img);
}

std::vector<double> sorted_compression(const std::vector<simulate::PlateForce>& f) {
  std::vector<double> v;
  for (const auto& p : f) v.push_back(p.compressive_n);
  std::sort(v.begin(), v.end());
  return v;
}

int tension_count(const std::vector<simulate::PlateForce>& f) {
  return static_cast<int>(
      std::count_if(f.begin(), f.end(), [](const auto& p) { return p.separation_n > 0; }));
}

void flatten_settings(const json& j, const std::string& prefix,
                      std::vector<std::pair<std::string, std::string>>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_object())
      flatten_settings(*it, key, out);
    else
      out.emplace_back(key, it->is_string() ? it->get<std::string>() : it->dump());
  }
}

// The 3D view's points: of every segment every other centreline vertex and its last one (the
// rods are smooth at that spacing and the report stays small), then the two plate centres of
// every umbrella.
class DisplayPoints {
 public:
  DisplayPoints(const core::Design& d, const Pose& layout) : design_(d) {
    for (const auto& seg : layout.segments) {
      std::vector<int> keep;
      for (int i = 0; i + 1 < static_cast<int>(seg.size()); i += 2) keep.push_back(i);
      keep.push_back(static_cast<int>(seg.size()) - 1);
      keep_.push_back(keep);
      count_ += keep.size();
    }
    centre_base_ = count_;
    count_ += 2 * d.umbrellas.size();
  }
  std::size_t count() const { return count_; }
  const std::vector<std::vector<int>>& kept() const { return keep_; }
  int centre(int umbrella, bool top) const {
    return static_cast<int>(centre_base_) + 2 * umbrella + (top ? 0 : 1);
  }
  std::vector<float> frame(const Pose& p) const {
    std::vector<float> xyz;
    xyz.reserve(3 * count_);
    auto put = [&xyz](const core::Vec3& v) {
      for (int k = 0; k < 3; ++k) xyz.push_back(static_cast<float>(v[k]));
    };
    for (std::size_t s = 0; s < keep_.size(); ++s)
      for (int i : keep_[s]) put(p.segments.at(s).at(i));
    for (const auto& u : design_.umbrellas) {
      put(p.joints.at(u.top_joint));
      put(p.joints.at(u.bottom_joint));
    }
    return xyz;
  }

 private:
  const core::Design& design_;
  std::vector<std::vector<int>> keep_;
  std::size_t count_ = 0, centre_base_ = 0;
};

// The umbrella a segment belongs to: a plate rod's plate, an arm's plate end (its other end is
// an X-joint shared by two umbrellas).
int segment_umbrella(const core::Design& d, const core::Segment& s) {
  for (int j : s.joints) {
    const core::Joint& jt = d.joints[j];
    if (jt.kind != core::JointKind::XJoint && !jt.umbrellas.empty()) return jt.umbrellas[0];
  }
  return -1;
}

// A plate of the view: the triangle fan from its centre to the outer ends of its plate rods,
// ordered by angle in the rest state (where every plate lies in a horizontal plane).
io::View3dScene::Plate view_plate(const core::Design& d, const DisplayPoints& pts, const Pose& rest, int u,
                                  bool top) {
  io::View3dScene::Plate pl;
  pl.id = fab::umbrella_label(u) + (top ? "/plate-top" : "/plate-bottom");  // the BOM's names
  pl.umbrella = u;
  pl.top = top;
  pl.centre = pts.centre(u, top);
  const int c = top ? d.umbrellas[u].top_joint : d.umbrellas[u].bottom_joint;
  std::vector<std::pair<double, int>> corners;
  int base = 0;
  for (std::size_t s = 0; s < d.segments.size(); ++s) {
    const auto& seg = d.segments[s];
    const auto& keep = pts.kept()[s];
    if (seg.kind == core::SegmentKind::Plate && (seg.joints[0] == c || seg.joints[1] == c)) {
      const bool far_is_end = seg.joints[0] == c;
      const int local = far_is_end ? keep.back() : keep.front();
      const core::Vec3 q = rest.segments[s][local] - rest.joints[c];
      corners.emplace_back(std::atan2(q.y(), q.x()),
                           base + (far_is_end ? static_cast<int>(keep.size()) - 1 : 0));
    }
    base += static_cast<int>(keep.size());
  }
  std::sort(corners.begin(), corners.end());
  if (corners.size() >= 3)
    for (std::size_t k = 0; k < corners.size(); ++k)
      pl.triangles.push_back({pl.centre, corners[k].second, corners[(k + 1) % corners.size()].second});
  return pl;
}

bool motion_fits(const Motion& m, const Pose& p) {
  auto fits = [&p](const Pose& q) {
    if (q.segments.size() != p.segments.size() || q.joints.size() != p.joints.size()) return false;
    for (std::size_t s = 0; s < p.segments.size(); ++s)
      if (q.segments[s].size() != p.segments[s].size()) return false;
    return true;
  };
  for (const auto& s : m.path)
    if (!fits(s.pose)) return false;
  for (const auto& s : m.modes)
    if (!fits(s.shape)) return false;
  return true;
}

// The 3D view of the validated state: its geometry, the rest state, the analysis' deployment
// path and mode shapes (validate/motion.json, when the analysis ran), deviations and forces.
io::View3dScene view3d_scene(const std::string& deployed_json, const DeployedPicture& pic,
                             const std::optional<Motion>& motion) {
  const simulate::DeployedState ds = simulate::deployed_state_from_json(io::read_json(deployed_json));
  const core::Design& d = ds.design;
  simulate::Model model(d, ds.options);
  const Pose rest = pose_of(model);
  model.set_state(ds.state);
  const Pose deployed = pose_of(model);
  const DisplayPoints pts(d, deployed);
  io::View3dScene v;
  v.points = pts.count();
  for (std::size_t s = 0; s < d.segments.size(); ++s) {
    v.beam_sizes.push_back(static_cast<int>(pts.kept()[s].size()));
    v.beam_umbrella.push_back(segment_umbrella(d, d.segments[s]));
    v.beam_is_plate.push_back(d.segments[s].kind == core::SegmentKind::Plate);
  }
  v.deployed.xyz = pts.frame(deployed);
  v.rest.xyz = pts.frame(rest);
  v.rest.deployment_fraction = 0;
  v.target = d.target;
  const double diag = std::max(pic.deviation.bbox_diagonal_mm, 1.0);
  v.beam_radius_mm = std::max(0.5 * std::sqrt(d.params.width * d.params.thickness), 0.0015 * diag);
  // Deviation: of the nearest midsurface sample, as in the pictures.
  for (std::size_t i = 0; i < v.points; ++i) {
    const core::Vec3 q(v.deployed.xyz[3 * i], v.deployed.xyz[3 * i + 1], v.deployed.xyz[3 * i + 2]);
    v.point_deviation_mm.push_back(
        static_cast<float>(pic.deviation.per_point_mm[nearest(pic.midsurface, q)]));
  }
  v.deviation_max_mm =
      std::max(1e-6, *std::max_element(pic.deviation.per_point_mm.begin(), pic.deviation.per_point_mm.end()));
  std::map<std::pair<int, bool>, double> force;
  for (const auto& f : pic.plates) force[{f.umbrella, f.top}] = f.compressive_n;
  for (std::size_t u = 0; u < d.umbrellas.size(); ++u) {
    const int ui = static_cast<int>(u);
    const core::Vec3 mid =
        0.5 * (deployed.joints[d.umbrellas[u].top_joint] + deployed.joints[d.umbrellas[u].bottom_joint]);
    const double dev = pic.deviation.per_point_mm[nearest(pic.midsurface, mid)];
    io::View3dScene::Umbrella um;
    um.id = fab::umbrella_label(ui);
    um.top_height_mm = d.umbrellas[u].top_height;
    um.bottom_height_mm = d.umbrellas[u].bottom_height;
    for (bool top : {true, false}) {
      io::View3dScene::Plate pl = view_plate(d, pts, rest, ui, top);
      pl.deviation_mm = dev;
      const auto f = force.find({ui, top});
      pl.compressive_n = f == force.end() ? 0 : f->second;
      (top ? um.top_plate : um.bottom_plate) = static_cast<int>(v.plates.size());
      v.plates.push_back(pl);
    }
    v.umbrellas.push_back(um);
  }
  if (motion && !motion_fits(*motion, deployed)) {
    spdlog::warn(
        "[report] validate/motion.json does not fit the validated design; the 3D view has no path or modes");
  } else if (motion) {
    for (const auto& s : motion->path) {
      io::View3dScene::Frame f;
      f.xyz = pts.frame(s.pose);
      f.deployment_fraction = s.deployment_fraction;
      f.converged = s.converged;
      v.path.push_back(f);
    }
    for (const auto& m : motion->modes)
      v.modes.push_back(
          {str_cat("mode ", m.index + 1, ", \u03bb = ", num(m.eigenvalue, 4)), pts.frame(m.shape)});
  }
  return v;
}

}  // namespace

bool optimized_worse_than_initial(const json& run) {
  const json before = run.value("deviation_initial", json::object());
  const json after = run.value("deviation_optimized", json::object());
  return before.contains("max_rel") && after.contains("max_rel") &&
         after["max_rel"].get<double>() > before["max_rel"].get<double>();
}

namespace {

// Which stages' outputs the report may use: those that ran in this run or were up to date
// (a failed stage, and the stages after it, may have left files of an older run).
class StageStatus {
 public:
  explicit StageStatus(const json& run) {
    for (const auto& s : run.value("stages", json::array())) stages_[s.value("stage", "")] = s;
  }
  bool usable(const std::string& name) const {
    const std::string st = status(name);
    return st == "ran" || st == "up to date" || st == "not converged";
  }
  std::string status(const std::string& name) const {
    const auto it = stages_.find(name);
    return it == stages_.end() ? "not run" : it->second.value("status", std::string("ran"));
  }
  std::string message(const std::string& name) const {
    const auto it = stages_.find(name);
    return it == stages_.end() ? "" : it->second.value("message", std::string());
  }

 private:
  std::map<std::string, json> stages_;
};

json read_if(bool usable, const std::string& path) {
  return usable ? io::read_json(path) : json::object();
}

const std::string kMissing = "-";

// "1.234" for a deployment's deviation, marked when the deployment did not converge.
std::string deviation_cell(const std::optional<DeployedPicture>& pic, const json& report, bool max) {
  if (!pic) return kMissing;
  const std::string v = pct(max ? pic->deviation.max_rel : pic->deviation.mean_rel);
  return report.value("converged", false) ? v : v + " (not converged)";
}

std::string converged_cell(const json& report) {
  if (report.empty()) return kMissing;
  return report.value("converged", false) ? "yes" : "no: " + report.value("reason", std::string("?"));
}

void status_notes(io::HtmlReport& html, const StageStatus& st, const json& preview) {
  if (!preview.empty() && !preview.value("converged", true))
    html.note("The preview deployment of the initial design did not converge (" +
                  preview.value("reason", std::string("?")) +
                  "): its figures below are of the last iterate and marked \"not converged\". The preview is "
                  "information only; the run went on.",
              true);
  for (const char* stage :
       {"design", "preview", "optimize", "plan", "validate", "analyze", "export", "layout"})
    if (st.status(stage) == "failed")
      html.note(
          std::string("Stage ") + stage + " failed: " + st.message(stage) +
              ". The run stopped there; the stages after it did not run, and this report shows what ran.",
          true);
}

// An optimised design that, deployed from rest, deviates more than the initial one reached another
// equilibrium than the one the optimiser tracked (umbrella meshes are often multistable; issue 18):
// the designer must not build it believing the optimised figure.
void worse_than_initial_note(io::HtmlReport& html, const json& run, const json& opt) {
  if (!optimized_worse_than_initial(run)) return;
  const double b = run["deviation_initial"]["max_rel"].get<double>();
  const double a = run["deviation_optimized"]["max_rel"].get<double>();
  std::string tracked;
  if (opt.contains("deviation_after") && opt["deviation_after"].contains("max_rel"))
    tracked = " (at the equilibrium the optimiser tracked: " +
              num(100 * opt["deviation_after"]["max_rel"].get<double>(), 4) + " %)";
  html.note(
      "The optimised design, deployed from rest, deviates more than the initial design: " + num(100 * a, 4) +
          " % against " + num(100 * b, 4) + " %" + tracked +
          ". The state a builder reaches is not the one the optimisation tracked: either the "
          "optimiser's attraction held a shape the structure does not keep on its own, or the design "
          "is multistable and the deployment from rest ends in another equilibrium. The figures below "
          "are those of the state reached by the plan (validate). Do not build it for the optimised "
          "figure; optimise the state reached from rest instead (\"reachable\": true in the run "
          "config's optimize section, or optimize --reachable)" +
          (opt.contains("reachable") ? std::string(" — done here: the rounds did not bring it below the "
                                                   "initial design")
                                     : std::string()) +
          ".",
      true);
}

void summary_section(io::HtmlReport& html, const json& run, const json& design_summary, const json& validate,
                     const std::optional<DeployedPicture>& before,
                     const std::optional<DeployedPicture>& after, const json& preview, const json& analysis,
                     const json& exported, const json& spacers) {
  html.heading("Summary");
  auto tension = [](const std::optional<DeployedPicture>& pic) {
    return pic ? num(tension_count(pic->plates)) : kMissing;
  };
  const json stiffness = analysis.value("stiffness", json::object());
  const json path = analysis.value("deployment_path", json::object());
  html.key_values(
      {{"input", run.value("input", std::string())},
       {"process", run.value("process", std::string())},
       {"umbrellas",
        design_summary.empty() ? kMissing : std::to_string(design_summary.value("umbrellas", 0))},
       {"joints", design_summary.empty() ? kMissing : std::to_string(design_summary.value("joints", 0))},
       {"degrees of freedom", validate.empty() ? kMissing : std::to_string(validate.value("dofs", 0))},
       {"deviation max, initial design (%)", deviation_cell(before, preview, true)},
       {"deviation max, optimised design (%)", deviation_cell(after, validate, true)},
       {"optimised design validated by",
        after ? "the simulator's default deployment from rest (attraction-guided, then released; placed by "
                "the correspondences)"
              : kMissing},
       {"deployment plan (plan/plan.json)",
        run.value("plan", json::object()).empty()
            ? kMissing
            : run["plan"].value("procedure", std::string()) +
                  (run["plan"].value("reaches_target", false)
                       ? ", reaches the optimised equilibrium: "
                       : ", does not reach the optimised equilibrium: ") +
                  pct(run["plan"]["final_deviation"].value("max_rel", 0.0)) + " % max deviation (best fit)"},
       {"deviation mean, initial design (%)", deviation_cell(before, preview, false)},
       {"deviation mean, optimised design (%)", deviation_cell(after, validate, false)},
       {"plates in tension (spacer cannot hold), initial", tension(before)},
       {"plates in tension, optimised", tension(after)},
       {"spacer check (spacers instead of actuators)",
        spacers.empty()                      ? kMissing
        : !spacers.value("converged", false) ? "not converged"
        : spacers.value("holds", false)
            ? "holds"
            : std::to_string(spacers.value("lost_contact", 0)) + " of " +
                  std::to_string(spacers.value("spacer_count", 0)) + " spacers lose contact"},
       {"lowest non-rigid stiffness eigenvalue (model units)",
        stiffness.empty() ? kMissing : num(stiffness.value("lowest_nontrivial", 0.0))},
       {"stiffness modes computed: rigid motions / non-rigid",
        stiffness.empty() ? kMissing
                          : std::to_string(stiffness.value("rigid_modes", 0)) + " / " +
                                std::to_string(stiffness.value("nonrigid_modes", 0))},
       {"bistable (energy barrier on the deployment path)", path.empty() ? kMissing
                                                            : path.value("has_interior_barrier", false)
                                                                ? "yes"
                                                                : "no"},
       {"parts", exported.empty() ? kMissing : std::to_string(exported.value("parts", 0))}});
}

void view3d_section(io::HtmlReport& html, const RunPaths& p, const DeployedPicture& after, bool with_motion) {
  std::optional<Motion> motion;
  std::string motion_problem;
  // The path and the modes are extras of the view: a damaged motion.json costs them, not the report.
  if (with_motion) try {
      motion = read_motion(p.path("validate/motion.json"));
    } catch (const InvalidInput& e) {
      motion_problem = e.what();
      spdlog::warn("[report] {}; the 3D view shows no deployment path and no modes", motion_problem);
    }
  const io::View3dScene scene = view3d_scene(p.path("validate/deployed.json"), after, motion);
  html.heading("3D view");
  if (!motion_problem.empty())
    html.note("The deployment path and the stiffness modes are missing from this view: " + motion_problem,
              true);
  html.paragraph(
      "The optimised design as validated, in 3D: beams as tubes, plates as triangles, spacers between "
      "the plate centres; the target surface translucent. Scenes: deviation from the target (the colours "
      "of the pictures below), plate forces (compression blue, tension red), the lowest non-rigid "
      "stiffness modes (animated), the flat rest state and the deployment path of the analysis (" +
      std::to_string(scene.path.size()) +
      " samples). Point at or click a part for its umbrella (ids as in the bill "
      "of materials). Without WebGL, and in print, the pictures below stand in.");
  html.view3d(scene);
}

void deviation_section(io::HtmlReport& html, const std::optional<DeployedPicture>& before,
                       const std::optional<DeployedPicture>& after, const json& preview, const json& validate,
                       const std::string& png_before, const std::string& png_after, double hi_mm) {
  html.heading("Deviation from the target");
  auto row = [](const std::string& name, const std::optional<DeployedPicture>& pic, const json& rep) {
    if (!pic) return std::vector<std::string>{name, kMissing, kMissing, kMissing, kMissing, "not run"};
    return std::vector<std::string>{name,
                                    deviation_cell(pic, rep, true),
                                    deviation_cell(pic, rep, false),
                                    num(pic->deviation.max_rel * pic->deviation.bbox_diagonal_mm),
                                    std::to_string(rep.value("newton_iterations", 0)),
                                    converged_cell(rep)};
  };
  html.table({"state", "max (%)", "mean (%)", "max (mm)", "Newton iterations", "converged"},
             {row("initial design (preview deployment)", before, preview),
              row(validate.contains("procedure")
                      ? "optimised design (validation: " +
                            validate["procedure"].value("name", std::string()) + ", from rest)"
                      : "optimised design (validation by the plan, from rest)",  // not run
                  after, validate)});
  if (validate.contains("procedure"))
    html.paragraph("The optimised design's figures: " + validated_procedure(validate) + ".");
  std::vector<io::HtmlReport::Picture> pics;
  if (before)
    pics.push_back({"image/png", png_before,
                    std::string("Initial design, deployed") +
                        (preview.value("converged", false) ? "" : " (NOT CONVERGED: the last iterate)") +
                        ": colour = deviation (mm) of the nearest midsurface sample"});
  if (after)
    pics.push_back(
        {"image/png", png_after, "Optimised design, deployed (validation solve), same colour scale"});
  if (!pics.empty()) {
    pics.push_back(
        {"image/svg+xml", io::colorbar_svg(0, hi_mm, "deviation, mm"), "colour scale (viridis), mm"});
    html.pictures(pics);
  }
}

void flattening_section(io::HtmlReport& html, const RunPaths& p, const json& design_summary) {
  html.heading("Flattened surface, grid and scale factors");
  html.paragraph(
      "Conformal flattening (" + design_summary["flattening"].value("method", std::string("?")) +
      "), one umbrella per grid triangle; the colour is each cell's conformal scale factor σ, from "
      "which its initial height follows (eq. 1). σ from " +
      num(design_summary["scale_factor"].value("min", 0.0)) + " to " +
      num(design_summary["scale_factor"].value("max", 0.0)) + " (max/min ratio " +
      num(design_summary["scale_factor"].value("ratio", 0.0)) + ").");
  html.svg(read_text(p.path("design/flat.svg")), "flattened surface",
           "Flattened target, grid overlay and scale factors");
}

// optimize --reachable (issue 18 item 3): per round, the optimiser's (tracked) equilibrium and the
// state a builder reaches from rest by the plan, and which round's design was kept.
void reachable_rounds(io::HtmlReport& html, const json& r) {
  const json& sel = r["reachable"];
  const json& cost = r["cost"];
  html.paragraph(
      "Optimised for the state reached from rest (optimize.reachable): every " +
      std::to_string(r.value("every", 0)) + " iterations the design is planned from its flat rest state (" +
      (r["plan"]["supports"].empty() ? std::string("no supports") : std::string("supports allowed")) +
      ") and the optimiser goes on from the equilibrium a builder reaches. Kept: round " +
      std::to_string(r.value("selected_round", -1)) + ", " + pct(sel["deviation"].value("max_rel", 0.0)) +
      " % from rest by \"" + sel.value("procedure", std::string()) + "\"" +
      (sel.value("same_as_tracked", false) ? ", the optimiser's own equilibrium" : "") + ". " +
      r.value("stop_reason", std::string()) + ". Cost: " + num(cost.value("wall_time_s", 0.0), 3) + " s, " +
      num(cost.value("deployments", 0.0), 3) + " deployments from rest (" +
      num(cost.value("relative_to_plain_optimisation", 0.0), 3) + "× the plain optimisation).");
  std::vector<std::vector<std::string>> rows;
  for (const auto& rd : r["rounds"]) {
    const json& reach = rd["reachable"];
    rows.push_back({std::to_string(rd.value("round", 0)), std::to_string(rd.value("iterations", 0)),
                    pct(rd["tracked"]["deviation"].value("max_rel", 0.0)),
                    pct(reach["deviation"].value("max_rel", 0.0)), reach.value("procedure", std::string()),
                    pct(rd.value("distance", 0.0)), reach.value("stable", false) ? "yes" : "no",
                    num(reach.value("lowest_eigenvalue", 0.0), 3), num(rd.value("wall_time_s", 0.0), 3)});
  }
  html.table({"round", "iterations", "optimiser's equilibrium, released (% max)", "from rest (% max)",
              "procedure", "apart (% of the diagonal)", "stable", "lowest eigenvalue", "seconds"},
             rows, "optimize/report.json reachable.rounds");
}

void optimisation_section(io::HtmlReport& html, const json& opt) {
  html.heading("Height optimisation");
  html.paragraph("NLopt " + opt.value("algorithm", std::string()) + ": " +
                 opt.value("status", std::string()) + " after " + std::to_string(opt.value("iterations", 0)) +
                 " iterations (" + std::to_string(opt.value("evaluations", 0)) + " equilibrium solves, " +
                 num(opt.value("optimization_time_s", 0.0), 3) + " s). Objective " +
                 opt.value("objective", std::string("fit,energy")) + ": J = (γ/U0)·E + (β/l0²)·T" +
                 (opt.value("weights", json::object()).value("force", 0.0) > 0
                      ? " + (ι/l0²)·D̂ (plates in tension)"
                      : "") +
                 ". Start: " + opt.value("start", std::string("preview")) + ".");
  std::vector<std::vector<std::string>> hist;
  for (const auto& h : opt["history"])
    hist.push_back({std::to_string(h.value("iteration", 0)), num(h["terms"].value("total", 0.0)),
                    num(h["terms"].value("energy", 0.0)), num(h["terms"].value("fit", 0.0)),
                    num(h["terms"].value("force", 0.0)),
                    std::to_string(h["terms"].value("tensile_plates", 0)),
                    num(h.value("gradient_norm", 0.0), 3), pct(h.value("deviation_max_rel", 0.0))});
  html.table({"iteration", "J", "energy term", "fit term", "force term", "plates in tension", "|dJ/dp|",
              "deviation max (%), with attraction"},
             hist);
  json top = opt["top_heights_mm"], bottom = opt["bottom_heights_mm"];
  if (opt.contains("reachable")) {
    reachable_rounds(html, opt["reachable"]);
    // The design written is the selected round's, not the plain optimisation's.
    const json& r = opt["reachable"];
    const int k = r.value("selected_round", -1);
    if (k >= 0 && k < static_cast<int>(r["rounds"].size())) {
      top = r["rounds"][k]["top_mm"];
      bottom = r["rounds"][k]["bottom_mm"];
    }
  }
  if (top.is_array() && !top.empty()) {
    std::vector<double> t = top.get<std::vector<double>>(), b = bottom.get<std::vector<double>>();
    html.pictures({{"image/svg+xml", io::bar_chart_svg(t, "optimised top heights per umbrella", "mm", 0),
                    "top heights (mm)"},
                   {"image/svg+xml", io::bar_chart_svg(b, "optimised bottom heights per umbrella", "mm", 0),
                    "bottom heights (mm)"}});
  }
}

// What the spacers need sideways: the arms' tangential force against μ × compression, and
// whether frictionless spacers would still hold.
std::string friction_note(const json& sc) {
  const int above = sc.value("above_friction", 0);
  if (above == 0) return "";
  const double socket = sc.value("socket_depth_mm", 0.0);
  std::string s =
      "; " + std::to_string(above) + " of " + std::to_string(sc.value("spacer_count", 0)) +
      " must take a lateral force above μ = " + num(sc.value("friction_coefficient", 0.0), 2) +
      " × their compression (up to " + num(sc.value("max_friction_ratio", 0.0), 3) +
      "×), so friction alone will not locate them: " +
      (socket > 0 ? "the plates' sockets (" + num(socket, 3) +
                        " mm deep, fab's spacer_socket_depth_mm) locate both ends"
                  : std::string("seat them (socket, pin or glue; the process profile has no sockets)"));
  const json f = sc.value("frictionless", json::object());
  if (!f.empty() && f.value("converged", false) && !f.value("holds", false))
    s += ", since frictionless spacers let " + std::to_string(f.value("lost_contact", 0)) +
         " open and the joints move by up to " + num(f.value("max_joint_displacement_mm", 0.0), 3) + " mm";
  return s;
}

// "holds" or "3 of 37 spacers lose contact (U001, U004, U012)", with the deviations.
std::string spacer_check_line(const json& sc) {
  std::string s =
      "Spacer check (the actuators replaced by the spacers that are built: a spacer pushes, never "
      "pulls): ";
  if (!sc.value("converged", false))
    return s + "the re-solve did not converge (" + sc.value("reason", "") + ").";
  if (sc.value("holds", false)) {
    s += "holds";
  } else {
    s += std::to_string(sc.value("lost_contact", 0)) + " of " + std::to_string(sc.value("spacer_count", 0)) +
         " spacers lose contact";
    std::string ids;
    for (const auto& id : sc["lost_contact_ids"]) ids += (ids.empty() ? "" : ", ") + id.get<std::string>();
    if (!ids.empty()) s += " (" + ids + ")";
    if (!sc.value("in_basin", false)) s += ", and the structure leaves the deployed state";
  }
  return s + ", deviation " + pct(sc["deviation_actuated"].value("max_rel", 0.0)) + " % → " +
         pct(sc["deviation_spacers"].value("max_rel", 0.0)) + " %, largest joint move " +
         num(sc.value("max_joint_displacement_mm", 0.0), 3) + " mm" + friction_note(sc) +
         " (validate/spacers.json: per spacer).";
}

// validate/equilibria.json (issue 18 item 1): the shapes a builder may end in from rest, said
// plainly: multistable or not, and which one is the target.
void equilibria_section(io::HtmlReport& html, const json& c) {
  html.heading("Equilibria from rest");
  const auto& eq = c["equilibria"];
  const int target = c["target"].is_number() ? c["target"].get<int>() : -1;
  bool mirrors = false;
  for (const auto& e : eq) mirrors = mirrors || e["mirror_of"].is_number();
  std::string text =
      "The optimised design deployed from its flat rest state by every standard procedure "
      "(all at once, staged, centre out, boundary in, and the simulator's guided default), "
      "beside the state built by the plan (\"given state\"): " +
      std::to_string(eq.size()) + " distinct equilibri" + (eq.size() == 1 ? "um" : "a") + ". ";
  if (c.value("multistable", false))
    text +=
        "The design is MULTISTABLE: which shape a builder gets depends on the procedure; follow the plan.";
  else
    text +=
        std::string("The design is monostable among the procedures tried") +
        (mirrors ? ", up to its mirror image (the flat assembly buckling the other way: bow it the target's "
                   "way first, as the plan says)."
                 : ".");
  if (target >= 0) text += " The target state is equilibrium " + std::to_string(target + 1) + ".";
  html.paragraph(text);
  std::vector<std::vector<std::string>> rows;
  for (std::size_t k = 0; k < eq.size(); ++k) {
    const auto& e = eq[k];
    std::string who;
    for (const auto& p : e["procedures"]) who += (who.empty() ? "" : ", ") + p.get<std::string>();
    rows.push_back({std::to_string(k + 1) + (static_cast<int>(k) == target ? " (target)" : ""), who,
                    pct(e["deviation"].value("max_rel", 0.0)), num(e.value("elastic_energy_nmm", 0.0)),
                    e["lowest_eigenvalue"].is_number() ? num(e["lowest_eigenvalue"].get<double>(), 3) : "—",
                    e.value("stable", false) ? "yes" : "no",
                    e["mirror_of"].is_number() ? "of " + std::to_string(e["mirror_of"].get<int>() + 1) : ""});
  }
  html.table({"equilibrium", "reached by", "deviation max (%)", "elastic energy (N·mm)", "lowest eigenvalue",
              "stable", "mirror image"},
             rows, "validate/equilibria.json");
}

// plan/plan.json: how a builder brings the flat assembly to the optimised equilibrium, in order.
// The plan's pictures (plan/step-NN.png) with their captions, and the colours' legend.
void plan_pictures(io::HtmlReport& html, const RunPaths& p, const json& plan) {
  if (!plan.contains("pictures")) return;
  std::vector<io::HtmlReport::Picture> pics;
  for (const auto& pic : plan["pictures"]["files"]) {
    const std::string file = p.path("plan/" + pic.value("file", std::string()));
    if (!fs::exists(file)) continue;
    pics.push_back({"image/png", read_text(file), pic.value("caption", std::string())});
  }
  if (pics.empty()) return;
  html.paragraph("The structure at the end of each step, placed on the target, one scale for all: " +
                 plan["pictures"].value("legend", std::string()) + ".");
  html.pictures(pics);
}

// plan/assembly-order.csv as a numbered table: the builder's checklist.
void assembly_order_table(io::HtmlReport& html, const RunPaths& p) {
  const std::string file = p.path("plan/assembly-order.csv");
  if (!fs::exists(file)) return;
  std::istringstream in(read_text(file));
  std::string line;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("order,", 0) == 0) continue;
    std::vector<std::string> cells;
    std::istringstream cs(line);
    for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
    cells.resize(9);
    // order, step, action, part, joint, position and height (the umbrella is in the part's name).
    rows.push_back({cells[0], cells[1], cells[2], cells[3], cells[5],
                    cells[6].empty() ? "" : cells[6] + ", " + cells[7], cells[8]});
  }
  html.table({"#", "step", "action", "part", "joint", "x, y (mm)", "height / bow (mm)"}, rows,
             "the builder's checklist, in order (plan/assembly-order.csv)");
}

void plan_section(io::HtmlReport& html, const RunPaths& p, const json& plan) {
  html.heading("Deployment plan");
  const bool reaches = plan.value("reaches_target", false);
  html.paragraph(
      "From the flat assembly to the optimiser's equilibrium, released (" +
      pct(plan["target"]["deviation"].value("max_rel", 0.0)) +
      " % max deviation): " + plan["procedure"].value("name", std::string()) + " — " +
      plan["procedure"].value("description", std::string()) +
      ". Simulated from rest step by step with nothing guiding the structure; the flat assembly is "
      "first bowed by hand the target's way (at most " +
      num(plan["initial_bow"].value("amplitude_mm", 0.0)) + " mm at a joint).");
  if (!reaches)
    html.note("No procedure tried reaches the optimised equilibrium: the closest ends " +
                  pct(plan["final"].value("distance_to_target", 0.0)) +
                  " % of the diagonal (joint RMS) from it, at " +
                  pct(plan["final"]["deviation"].value("max_rel", 0.0)) +
                  " % max deviation. A builder gets another equilibrium than the one optimised.",
              true);
  std::vector<std::vector<std::string>> rows;
  for (const auto& st : plan["steps"]) {
    const std::size_t spacers = st["umbrellas"].size();
    rows.push_back({std::to_string(st.value("number", 0)), st.value("label", std::string()),
                    spacers == 0 ? "all" : std::to_string(spacers), std::to_string(st["supports"].size()),
                    st.contains("deviation") ? pct(st["deviation"].value("max_rel", 0.0)) : "",
                    st.contains("elastic_energy_nmm") ? num(st.value("elastic_energy_nmm", 0.0)) : "",
                    std::to_string(st.value("newton_iterations", 0))});
  }
  html.table({"step", "what the builder does", "umbrellas with spacers", "supports", "deviation max (%)",
              "elastic energy (N·mm)", "Newton iterations"},
             rows, "the plan, in order (plan/plan.json)");
  if (!plan["supports"].empty()) {
    std::vector<std::vector<std::string>> posts;
    int k = 0;
    for (const auto& sp : plan["supports"])
      posts.push_back({"S" + std::to_string(++k), std::to_string(sp.value("joint", -1)),
                       num(sp["position_mm"][0].get<double>()) + ", " +
                           num(sp["position_mm"][1].get<double>()) + ", " +
                           num(sp["position_mm"][2].get<double>()),
                       num(sp.value("post_height_mm", 0.0))});
    html.table(
        {"post", "joint", "position (mm)", "height above the floor (mm)"}, posts,
        "temporary supports: place them first, remove them when every spacer is in (plan/supports.step, "
        "supports.stl, supports-floor.dxf)");
  }
  plan_pictures(html, p, plan);
  assembly_order_table(html, p);
  std::vector<std::vector<std::string>> tried;
  for (const auto& t : plan["tried"])
    tried.push_back({t.value("name", std::string()), t.value("reason", std::string()),
                     t["distance_to_target"].is_number() ? pct(t["distance_to_target"].get<double>()) : "—",
                     pct(t["deviation"].value("max_rel", 0.0))});
  html.table({"procedure tried", "simulation", "distance to the target (% of the diagonal, joint RMS)",
              "deviation max (%)"},
             tried, "every attempt, simplest first");
}

void plate_forces_section(io::HtmlReport& html, const std::optional<DeployedPicture>& before,
                          const std::optional<DeployedPicture>& after, const json& spacers) {
  html.heading("Plate forces");
  std::string text =
      "Normal force of the arms on each plate (positive: compression, which a spacer holds; red: tension, "
      "which it cannot), sorted.";
  std::vector<io::HtmlReport::Picture> pics;
  if (before) {
    text += " Initial: " + num(tension_count(before->plates)) + " of " +
            std::to_string(before->plates.size()) + " plates in tension.";
    pics.push_back({"image/svg+xml",
                    io::bar_chart_svg(sorted_compression(before->plates), "initial design", "N", 0),
                    "initial design: compressive force per plate (N)"});
  }
  if (after) {
    text += " Optimised: " + num(tension_count(after->plates)) + ".";
    pics.push_back({"image/svg+xml",
                    io::bar_chart_svg(sorted_compression(after->plates), "optimised design", "N", 0),
                    "optimised design: compressive force per plate (N)"});
  }
  html.paragraph(text);
  if (!spacers.empty()) html.paragraph(spacer_check_line(spacers));
  html.pictures(pics);
}

void analysis_sections(io::HtmlReport& html, const RunPaths& p, const json& analysis) {
  html.heading("Energy along the deployment path");
  html.paragraph(
      std::string(
          "Elastic energy (N·mm) as every umbrella's plate separation moves from the rest state to the "
          "deployed one (Fig. 13). ") +
      (analysis["deployment_path"].value("has_interior_barrier", false)
           ? "There is an energy barrier: the deployed state is stable on its own (bistable)."
           : "No energy barrier: the structure needs its spacers to stay deployed."));
  html.svg(read_text(p.path("validate/path.svg")), "deployment path",
           "Elastic energy along the deployment path");

  html.heading("Lowest stiffness modes");
  const auto& sm = analysis["stiffness"];
  const auto ev = sm["eigenvalues"].get<std::vector<double>>();
  const auto rigid = sm.value("rigid", std::vector<bool>(ev.size(), false));
  const auto share = sm.value("rigid_share", std::vector<double>(ev.size(), 0.0));
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < ev.size(); ++i)
    rows.push_back({std::to_string(i + 1), num(ev[i], 5), i < share.size() ? num(share[i], 3) : kMissing,
                    i < rigid.size() && rigid[i] ? "rigid motion" : ""});
  html.paragraph(
      "Generalised eigenvalues λ of H v = λ M v (Hessian without the attraction term, consistent mass "
      "matrix), model units: the smallest non-rigid λ says how floppy the deployed structure is. A mode is "
      "a rigid motion when more than half of it (in the mass norm) lies in the span of the six rigid "
      "motions at the deployed state.");
  html.table({"mode", "λ", "rigid share", ""}, rows);
}

void bom_section(io::HtmlReport& html, const json& bom, const json& exported) {
  html.heading("Bill of materials");
  std::vector<std::vector<std::string>> rows;
  for (auto it = bom["part_counts"].begin(); it != bom["part_counts"].end(); ++it)
    rows.push_back({it.key(), it->dump()});
  html.table({"part kind", "count"}, rows);
  std::vector<std::vector<std::string>> vol;
  for (auto it = bom["volume_mm3_by_material"].begin(); it != bom["volume_mm3_by_material"].end(); ++it)
    vol.push_back({it.key(), num(it->get<double>() / 1000, 5)});
  html.table({"material", "volume (cm³)"}, vol);
  const auto& sp = bom["spacer_heights"];
  if (sp.is_array() && !sp.empty()) {
    double lo = 1e300, hi = -1e300;
    for (const auto& s : sp)
      lo = std::min(lo, s.value("height_mm", 0.0)), hi = std::max(hi, s.value("height_mm", 0.0));
    html.paragraph(std::to_string(sp.size()) + " spacers, " + num(lo) + " to " + num(hi) +
                   " mm tall (fab/bom.csv lists each).");
  }
  if (bom.contains("deployment")) {
    const json& dep = bom["deployment"];
    std::string text = "Deployment (" + dep.value("plan", std::string()) + ", " +
                       dep.value("procedure", std::string()) + ", " + std::to_string(dep.value("steps", 0)) +
                       " step(s)): fab/bom.csv gives each spacer its plan_step and fab/bom-assembly.csv the "
                       "steps of both umbrellas every beam joins.";
    const auto& posts = dep["support_posts"];
    if (!posts.empty()) {
      text += " " + std::to_string(posts.size()) + " temporary support post(s):";
      for (const auto& post : posts)
        text += " " + post.value("part", std::string()) + " " + num(post.value("height_mm", 0.0)) + " mm;";
      text += " placed before the first step, removed at the end (plan/supports.step, supports.stl).";
    }
    html.paragraph(text);
  }
  if (exported.contains("design_rules")) {
    const auto& r = exported["design_rules"];
    std::vector<std::vector<std::string>> failed;
    for (const auto& c : r["checks"])
      if (!c.value("pass", true))
        failed.push_back({c.value("part", std::string()), c.value("rule", std::string()),
                          num(c.value("measured_mm", 0.0)),
                          num(c.value("min_mm", 0.0)) + " .. " + num(c.value("max_mm", 0.0))});
    html.paragraph("Design-rule checks of the process: " + std::to_string(r["checks"].size()) + " checks, " +
                   std::to_string(r.value("failures", 0)) + " failed.");
    if (!failed.empty()) {
      if (failed.size() > 40) failed.resize(40);
      html.table({"part", "rule", "measured (mm)", "allowed (mm)"}, failed, "failed checks (first 40)");
    }
  }
}

void layout_section(io::HtmlReport& html, const RunPaths& p) {
  html.heading("Layout");
  if (fs::exists(p.path("layout/layout.json"))) {
    const json layout = io::read_json(p.path("layout/layout.json"));
    html.paragraph(
        "CNC stock sheets (libnest2d on convex footprints, re-checked by an independent validator): " +
        std::to_string(layout["sheets"].size()) + " sheet(s), overall utilisation " +
        pct(layout.value("utilisation", 0.0)) + " %.");
  }
  if (fs::exists(p.path("layout/bed.json"))) {
    const json bed = io::read_json(p.path("layout/bed.json"));
    const int copies = bed.value("copies", 1);
    html.paragraph("SLS build volume: " + std::to_string(copies) + (copies == 1 ? " copy" : " copies") +
                   " of the one-piece print and its spacers in " + std::to_string(bed["beds"].size()) +
                   " bed(s); packing density " + pct(bed.value("density_used", 0.0)) +
                   " % of the used volume, " + pct(bed.value("density_full", 0.0)) +
                   " % of the full bed (layout/bed*.stl and bed*.3mf, in mm, are ready to print).");
  }
  std::vector<io::HtmlReport::Picture> pics;
  std::vector<fs::path> svgs;
  for (const auto& e : fs::directory_iterator(p.path("layout")))
    if (e.path().extension() == ".svg") svgs.push_back(e.path());
  std::sort(svgs.begin(), svgs.end());
  for (const auto& s : svgs) pics.push_back({"image/svg+xml", read_text(s.string()), s.filename().string()});
  if (!pics.empty()) html.pictures(pics);
}

void settings_section(io::HtmlReport& html, const json& run) {
  html.heading("Settings and run");
  std::vector<std::pair<std::string, std::string>> kv;
  flatten_settings(run["settings"], "", kv);
  html.key_values(kv);
  std::vector<std::vector<std::string>> st;
  for (const auto& s : run["stages"]) {
    std::string status = s.value("status", std::string(s.value("skipped", false) ? "up to date" : "ran"));
    if (status == "up to date") status = "up to date (skipped)";
    const std::string message = s.value("message", std::string());
    st.push_back({s.value("stage", std::string()), message.empty() ? status : status + ": " + message,
                  num(s.value("seconds", 0.0), 3)});
  }
  html.table({"stage", "status", "seconds"}, st);
}

}  // namespace

void write_report(const RunPaths& p, const json& run) {
  const StageStatus st(run);
  const json design_summary = read_if(st.usable("design"), p.path("design/summary.json"));
  const json preview = read_if(st.usable("preview"), p.path("preview/report.json"));
  const json validate = read_if(st.usable("validate"), p.path("validate/report.json"));
  const json opt = read_if(st.usable("optimize"), p.path("optimize/report.json"));
  const json analysis = read_if(st.usable("analyze"), p.path("validate/analysis.json"));
  const json spacers = read_if(st.usable("analyze") && fs::exists(p.path("validate/spacers.json")),
                               p.path("validate/spacers.json"));
  const json exported = read_if(st.usable("export"), p.path("fab/export.json"));
  const json bom = read_if(st.usable("export"), p.path("fab/bom.json"));

  std::optional<DeployedPicture> before, after;
  if (st.usable("preview")) before = deployed_picture(p.path("preview/deployed.json"));
  if (st.usable("validate")) after = deployed_picture(p.path("validate/deployed.json"));
  double hi_mm = 1e-9;
  for (const auto* pic : {&before, &after})
    if (*pic)
      hi_mm = std::max(
          hi_mm, *std::max_element((*pic)->vertex_deviation_mm.begin(), (*pic)->vertex_deviation_mm.end()));
  const std::string png_before =
      before ? render_png(*before, hi_mm, p.path("report/deployed-initial.png")) : "";
  const std::string png_after =
      after ? render_png(*after, hi_mm, p.path("report/deployed-optimized.png")) : "";

  const std::string name = fs::path(run.value("input", std::string("design"))).filename().string();
  io::HtmlReport html("umbrella-fab report: " + name);
  const auto* any = after ? &after : &before;
  html.paragraph(
      "An umbrella mesh for " + name +
      ", from the target surface to fabrication files. All lengths in mm, "
      "forces in N. Deviations use the paper's metric (Fig. 10): distances of the deployed midsurface "
      "samples (X-joints and plate-centre midpoints) to the target, relative to the target's bounding-box "
      "diagonal" +
      (*any ? " (" + num((**any).deviation.bbox_diagonal_mm, 5) + " mm)." : "."));
  status_notes(html, st, preview);
  worse_than_initial_note(html, run, opt);
  if (run.value("quick", false) && !opt.empty())
    html.note("Quick run: the optimisation stopped after " + std::to_string(opt.value("iterations", 0)) +
                  " iterations; run without --quick for the converged design.",
              true);

  summary_section(html, run, design_summary, validate, before, after, preview, analysis, exported, spacers);
  if (after) view3d_section(html, p, *after, !analysis.empty() && fs::exists(p.path("validate/motion.json")));
  if (before || after)
    deviation_section(html, before, after, preview, validate, png_before, png_after, hi_mm);
  if (st.usable("design") && fs::exists(p.path("design/flat.svg")))
    flattening_section(html, p, design_summary);
  if (!opt.empty()) optimisation_section(html, opt);
  if (st.usable("plan")) plan_section(html, p, io::read_json(p.path("plan/plan.json")));
  if (st.usable("analyze") && fs::exists(p.path("validate/equilibria.json")))
    equilibria_section(html, io::read_json(p.path("validate/equilibria.json")));
  if (before || after) plate_forces_section(html, before, after, spacers);
  if (!analysis.empty()) analysis_sections(html, p, analysis);
  if (!bom.empty()) bom_section(html, bom, exported);
  if (st.usable("layout")) layout_section(html, p);
  settings_section(html, run);
  html.write(p.path("report.html"));
}

}  // namespace umbrella::cli::run
