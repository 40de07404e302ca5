// umbrella_fab.deploy, Deployment and analyze: the `deploy` and `analyze` subcommands as calls.
#include <cmath>
#include <cstdio>
#include <memory>

#include "convert.hpp"
#include "deploy_bindings.hpp"
#include "design_bindings.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/core/json_text.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella/simulate/analysis_document.hpp"
#include "umbrella/simulate/deployed_state.hpp"
#include "umbrella/simulate/deployment_report.hpp"
#include "umbrella/simulate/equilibria.hpp"
#include "umbrella/simulate/scene.hpp"

namespace umbrella::python {
namespace {

// The scene argument: a scene file, a scene document (dict) or None, applied on `base`.
simulate::Scene scene_argument(const py::object& scene, const simulate::DeploymentOptions& base,
                               bool* lists_weights) {
  if (scene.is_none()) return simulate::Scene{"", "", base};
  nlohmann::json doc;
  if (is_path(scene)) {
    const std::string path = path_string(scene);
    doc = core::read_json_file(path);
    *lists_weights = doc.is_object() && doc.contains("solver") && doc["solver"].is_object() &&
                     doc["solver"].contains("weights");
    return simulate::read_scene(path, base);
  }
  doc = to_json(scene, "scene");
  *lists_weights = doc.is_object() && doc.contains("solver") && doc["solver"].is_object() &&
                   doc["solver"].contains("weights");
  return simulate::scene_from_json(doc, base);
}

// The `deploy` flags by the same names (final_check=False is --no-check): a given option
// overrides the scene, an absent one keeps the scene's value.
void apply_options(Kwargs& kw, simulate::DeploymentOptions& opt) {
  if (kw.has("mode")) {
    const std::string mode = kw.get<std::string>("mode", "direct");
    UMBRELLA_REQUIRE(mode == "direct" || mode == "staged", "--mode: \"", mode, "\" is not direct or staged");
    opt.mode = mode == "staged" ? simulate::DeploymentMode::Staged : simulate::DeploymentMode::Direct;
  }
  if (kw.has("steps")) opt.staged_steps = kw.get<int>("steps", opt.staged_steps);
  if (kw.has("subdivisions")) opt.model.edges_per_segment = kw.get<int>("subdivisions", 10);
  if (kw.has("spacing_factor")) opt.spacing_factor = kw.get<double>("spacing_factor", 0);
  if (kw.has("attraction")) opt.attraction = kw.get<double>("attraction", 0.1);
  if (kw.has("pin")) opt.pin = kw.get<bool>("pin", false);
  if (kw.has("final_check")) opt.final_check = kw.get<bool>("final_check", true);
  if (kw.get<bool>("fast", false)) simulate::use_fast_continuation(opt);
  if (kw.has("round_tolerance")) opt.round_tolerance = kw.get<double>("round_tolerance", 0);
  if (kw.has("nonmonotone_window")) opt.newton.nonmonotone_window = kw.get<int>("nonmonotone_window", 1);
  if (kw.has("energy_limit")) opt.newton.energy_increase_limit = kw.get<double>("energy_limit", 2.5);
  if (kw.has("tolerance")) opt.newton.gradient_tolerance = kw.get<double>("tolerance", 1e-8);
  if (kw.has("max_iterations")) opt.newton.max_iterations = kw.get<int>("max_iterations", 300);
  if (kw.has("weights")) opt.weights = kw.get<std::vector<double>>("weights", {});
}

std::string not_converged_message(const simulate::DeploymentReport& rep) {
  char g[32];
  std::snprintf(g, sizeof g, "%.3e", rep.gradient_norm);
  return str_cat("deployment did not converge: ", rep.reason, " (|g| = ", g, " after ", rep.newton_iterations,
                 " Newton iterations)");
}

PyDeployment deploy(const py::object& input, const py::object& scene_arg, const py::kwargs& kwargs) {
  Kwargs kw("deploy", kwargs);
  const PyDeployment* start =
      py::isinstance<PyDeployment>(input) ? &input.cast<const PyDeployment&>() : nullptr;
  bool lists_weights = false;
  simulate::Scene scene = scene_argument(
      scene_arg, start ? start->state.scene.options : simulate::DeploymentOptions{}, &lists_weights);
  if (start && scene_arg.is_none()) scene = start->state.scene;
  simulate::DeploymentOptions& opt = scene.options;
  const bool weights_given = kw.has("weights");
  apply_options(kw, opt);
  auto progress = std::make_shared<Callback>(kw.raw("callback"));
  kw.finish();

  std::optional<simulate::Model> model;
  if (start) {
    const simulate::Model& m = start->state.model;
    UMBRELLA_REQUIRE(
        opt.model.edges_per_segment == m.options().edges_per_segment, "deploy --from: the state has ",
        m.options().edges_per_segment,
        " edges per segment; a re-solve cannot change them (--subdivisions, solver.subdivisions)");
    // As `deploy --from`: a deployed state re-solved at the last actuator weight.
    if (!weights_given && !lists_weights && !opt.weights.empty()) opt.weights = {opt.weights.back()};
    opt.from_current_state = true;
    model = m;
  } else if (py::isinstance<PyDesign>(input)) {
    model.emplace(input.cast<const PyDesign&>().design, opt.model);
  } else {
    UMBRELLA_REQUIRE(is_path(input), "deploy: expected a Design, a Deployment or a design file");
    model.emplace(core::read_design(path_string(input)), opt.model);
  }
  opt.newton.on_iteration = [progress](int it, double energy, double g) { progress->call(it, energy, g); };

  PyDeployment out{simulate::LoadedDeployment{*model, scene, true}, std::nullopt, nullptr};
  {
    py::gil_scoped_release nogil;
    simulate::Model& m = out.state.model;
    out.report = simulate::deploy(m, opt);
    const simulate::PhysicalCheck checks =
        simulate::check_physical(m, *out.report, opt.newton.gradient_tolerance);
    out.report_json = simulate::deployment_report_document(*out.report, scene, checks);
  }
  out.state.scene.options.newton.on_iteration = nullptr;  // the callback belongs to this call only
  if (!out.report->converged) throw SolverFailure(not_converged_message(*out.report), out.report_json);
  return out;
}

py::dict analyze(const PyDeployment& d, int modes, int path, const py::object& plot, const py::object& csv,
                 const py::object& callback) {
  UMBRELLA_REQUIRE(modes >= 0 && modes <= 200, "--modes: ", modes, " is not in 0..200");
  UMBRELLA_REQUIRE(path >= 0 && path <= 1000, "--path: ", path, " is not in 0..1000");
  simulate::LoadedDeployment state = d.state;  // the analyses move the model; the Deployment stays
  const auto progress = std::make_shared<Callback>(callback);
  simulate::AnalysisDocument a;
  {
    py::gil_scoped_release nogil;
    const simulate::Equilibrium eq = simulate::require_equilibrium(state, d.source, "the analysis");
    a = simulate::analyse_deployment(state, eq, modes, path,
                                     [&](double f, const std::string& what) { progress->call(f, what); });
  }
  if (path > 0 && !plot.is_none()) {
    const std::string svg = simulate::deployment_path_svg(a.path);
    core::write_file_atomically(path_string(plot), [&](std::ostream& os) { os << svg; });
  }
  if (path > 0 && !csv.is_none())
    core::write_file_atomically(path_string(csv),
                                [&](std::ostream& os) { os << simulate::deployment_path_csv(a.path); });
  py::dict r = to_python(a.report);
  if (modes > 0) {
    py::list vectors;
    for (const auto& v : a.modes.vectors) vectors.append(py::array_t<double>(v.size(), v.data()));
    r["mode_vectors"] = vectors;
  }
  return r;
}

py::dict deviation_dict(py::object self) {
  const PyDeployment& d = self.cast<const PyDeployment&>();
  UMBRELLA_REQUIRE(d.report, "deviation: the state was read from a file; its report is not recorded");
  const simulate::Deviation& dev = d.report->deviation;
  py::array_t<double> per_point(static_cast<py::ssize_t>(dev.per_point_mm.size()), dev.per_point_mm.data(),
                                self);
  per_point.attr("flags").attr("writeable") = false;
  py::dict r;
  r["max_rel"] = dev.max_rel;
  r["mean_rel"] = dev.mean_rel;
  r["bbox_diagonal_mm"] = dev.bbox_diagonal_mm;
  r["per_point_mm"] = per_point;
  return r;
}

// analyze --equilibria as a call: the census of the stable equilibria a builder may reach.
py::dict equilibria(const PyDeployment& d, double same_tolerance) {
  simulate::CensusOptions o;
  o.same_tolerance = same_tolerance;
  o.validate();
  simulate::LoadedDeployment state = d.state;
  nlohmann::json j;
  {
    py::gil_scoped_release nogil;
    simulate::require_equilibrium(state, d.source, "the census");
    j = simulate::census_to_json(
        simulate::equilibrium_census(state.model.design(), state.scene.options, state.model.state(), o));
  }
  return to_python(j);
}

// umbrella-fab plan as a call: the plan document (dict) and the state it ends in (a Deployment).
py::tuple plan(const PyDeployment& d, double same_tolerance, int stages, bool orders,
               const std::vector<int>& supports) {
  simulate::PlanOptions o;
  o.same_tolerance = same_tolerance;
  o.stages = stages;
  o.try_orders = orders;
  o.support_counts = supports;
  o.validate();
  simulate::LoadedDeployment state = d.state;
  nlohmann::json j;
  simulate::DeploymentPlan p;
  {
    py::gil_scoped_release nogil;
    simulate::require_equilibrium(state, d.source, "the plan");
    p = simulate::plan_deployment(state.model.design(), state.scene.options, state.model.state(), o);
    j = simulate::plan_to_json(p);
  }
  simulate::LoadedDeployment final_state = state;
  final_state.model.set_state(p.outcome.state);
  final_state.scene.options.from_current_state = false;
  return py::make_tuple(to_python(j),
                        PyDeployment{final_state, std::nullopt, nullptr, "the plan's final state"});
}

}  // namespace

void bind_deploy(py::module_& m) {
  py::class_<PyDeployment>(m, "Deployment",
                           "A deployed state: the model, its scene and the deployment report.")
      .def_static(
          "load",
          [](const py::object& path) {
            const std::string p = path_string(path);
            return PyDeployment{simulate::load_deployment(p), std::nullopt, nullptr, p};
          },
          py::arg("path"), "Reads a deployed.json (deploy / run output).")
      .def(
          "save",
          [](const PyDeployment& d, const py::object& path) {
            io::write_json(path_string(path),
                           simulate::deployed_state_to_json(d.state.model, d.state.scene.options));
          },
          py::arg("path"), "Writes the deployed state as `deploy -o` does (JSON, mm).")
      .def(
          "save_mesh",
          [](const PyDeployment& d, const py::object& path) {
            io::write_triangle_mesh(path_string(path), simulate::deployed_mesh(d.state.model));
          },
          py::arg("path"), "Writes the deployed beams and plates as a triangle mesh (.ply, .obj, ...; mm).")
      .def(
          "save_report",
          [](const PyDeployment& d, const py::object& path) {
            UMBRELLA_REQUIRE(!d.report_json.is_null(),
                             "save_report: the state was read from a file; no report");
            io::write_json(path_string(path), d.report_json);
          },
          py::arg("path"), "Writes the deployment report as `deploy --report` does.")
      .def_property_readonly(
          "joints",
          [](const PyDeployment& d) { return points_array(simulate::joint_positions_mm(d.state.model)); },
          "Deployed joint positions, (joints, 3) mm, in the design's joint order.")
      .def_property_readonly(
          "centrelines",
          [](const PyDeployment& d) {
            const simulate::RodGeometry g = d.state.model.rod_geometry();
            py::list l;
            for (const auto& rod : g.vertices) l.append(points_array(rod, d.state.model.length_scale()));
            return l;
          },
          "Every rod's centreline: a list (one per segment) of (edges + 1, 3) arrays, mm.")
      .def_property_readonly(
          "x",
          [](py::object self) {
            const Eigen::VectorXd& x = self.cast<const PyDeployment&>().state.model.x();
            py::array_t<double> a(x.size(), x.data(), self);
            a.attr("flags").attr("writeable") = false;
            return a;
          },
          "The model's variables (normalised units; a read-only view).")
      .def_property_readonly(
          "mesh",
          [](const PyDeployment& d) { return mesh_to_python(simulate::deployed_mesh(d.state.model)); })
      .def_property_readonly("design",
                             [](const PyDeployment& d) {
                               return PyDesign{d.state.model.design(), nullptr};
                             })
      .def_property_readonly(
          "scene", [](const PyDeployment& d) { return to_python(simulate::scene_to_json(d.state.scene)); })
      .def_property_readonly("converged",
                             [](const PyDeployment& d) { return !d.report || d.report->converged; })
      .def_property_readonly(
          "report",
          [](const PyDeployment& d) -> py::object {
            return d.report_json.is_null() ? py::none() : to_python(d.report_json);
          },
          "The `deploy --report` document (dict); None for a state read from a file.")
      .def_property_readonly("deviation", &deviation_dict,
                             "max_rel, mean_rel (fractions of the target diagonal), bbox_diagonal_mm and "
                             "per_point_mm (a read-only view) of the final state.")
      .def_property_readonly(
          "energy",
          [](const PyDeployment& d) {
            UMBRELLA_REQUIRE(d.report, "energy: the state was read from a file; its report is not recorded");
            py::dict r;
            for (const auto& [name, e] : d.report->energies) r[py::str(name)] = e;
            return r;
          },
          "Energy per term at the final state (model units, as report['energy']).")
      .def("__repr__", [](const PyDeployment& d) {
        return str_cat("<umbrella_fab.Deployment: ", d.state.model.design().umbrellas.size(), " umbrellas, ",
                       d.state.model.num_dofs(), " DoFs",
                       d.report ? (d.report->converged ? ", converged" : ", not converged") : "", ">");
      });

  m.def("deploy", &deploy, py::arg("design"), py::arg("scene") = py::none(),
        "Deploys a Design (or a design file) to its target plate separation; a Deployment is re-solved "
        "instead (`deploy --from`). scene: a scene file or document. Options as the `deploy` flags: mode, "
        "steps, subdivisions, spacing_factor, attraction, weights, energy_limit, tolerance, max_iterations, "
        "pin, final_check, fast, round_tolerance, nonmonotone_window; callback(iteration, energy, |g|) "
        "after every Newton iteration. Raises SolverError (with .report) when it does not converge. The GIL "
        "is released while it solves.");
  m.def(
      "analyze", &analyze, py::arg("deployment"), py::arg("modes") = 16, py::arg("path") = 0,
      py::arg("plot") = py::none(), py::arg("csv") = py::none(), py::arg("callback") = py::none(),
      "Plate forces, `modes` non-rigid stiffness modes and the energy along `path` deployment-path intervals "
      "of a deployed equilibrium (the `analyze` report as a dict, plus mode_vectors). plot / csv: files for "
      "the path energy. callback(fraction, what). Raises ValueError for a state that is not an equilibrium "
      "of its scene.");
  m.def("equilibria", &equilibria, py::arg("deployment"), py::arg("same_tolerance") = 2e-3,
        "Multistability (analyze --equilibria): deploys the design from rest by every procedure `plan` knows "
        "and "
        "the guided default, adds this state and returns the census (dict): the distinct stable equilibria "
        "with their procedures, deviation, energy, lowest eigenvalue and mirror_of; multistable; target.");
  m.def("plan", &plan, py::arg("deployment"), py::arg("same_tolerance") = 2e-3, py::arg("stages") = 4,
        py::arg("orders") = true, py::arg("supports") = std::vector<int>{3, 6, 12, 24},
        "A deployment plan from the flat rest state to this equilibrium (umbrella-fab plan): returns (plan, "
        "final) with plan the plan.json document (dict; plan['reaches_target'] says whether it does) and "
        "final the Deployment it ends in. The GIL is released while it solves.");
}

}  // namespace umbrella::python
