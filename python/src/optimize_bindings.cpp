// umbrella_fab.optimize: the height optimisation of `optimize` / run's optimize stage as a call.
#include <cmath>
#include <memory>

#include "convert.hpp"
#include "deploy_bindings.hpp"
#include "design_bindings.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/optimization.hpp"
#include "umbrella/simulate/target_surface.hpp"

namespace umbrella::python {
namespace {

py::dict record_dict(const design::IterationRecord& r) {
  py::dict d;
  d["iteration"] = r.iteration;
  d["evaluations"] = r.evaluations;
  d["objective"] = r.terms.total;
  d["energy"] = r.terms.energy;
  d["fit"] = r.terms.fit;
  d["force"] = r.terms.force;
  d["tensile_plates"] = r.terms.tensile_plates;
  d["gradient_norm"] = r.gradient_norm;
  d["projected_gradient_norm"] = r.projected_gradient_norm;
  d["deviation_max_rel"] = r.deviation_max_rel;
  return d;
}

// The optimisation's options by the names of run's `optimize` settings and the `optimize` flags.
design::OptimizationOptions optimization_options(Kwargs& kw) {
  design::OptimizationOptions opt;
  opt.fit_weight = kw.get<double>("fit_weight", opt.fit_weight);
  opt.energy_weight = kw.get<double>("energy_weight", opt.energy_weight);
  opt.force_weight = kw.get<double>("force_weight", 0.0);
  if (kw.has("force_threshold")) opt.force_threshold_n = kw.get<double>("force_threshold", 0);
  opt.single_height = kw.get<bool>("single_height", false);
  opt.algorithm = design::optimization_algorithm_from_string(kw.get<std::string>("algorithm", "lbfgs"));
  opt.max_iterations = kw.get<int>("max_iterations", opt.max_iterations);
  opt.convergence.window = kw.get<int>("converge_window", opt.convergence.window);
  opt.convergence.objective_change = kw.get<double>("converge_objective", opt.convergence.objective_change);
  opt.convergence.deviation_change = kw.get<double>("converge_deviation", opt.convergence.deviation_change);
  opt.relative_objective_tolerance = kw.get<double>("ftol", opt.relative_objective_tolerance);
  opt.relative_parameter_tolerance = kw.get<double>("xtol", opt.relative_parameter_tolerance);
  opt.equilibrium.max_iterations = kw.get<int>("equilibrium_iterations", opt.equilibrium.max_iterations);
  opt.max_height_step = kw.get<double>("max_height_step", opt.max_height_step);
  opt.adapt_height_step = kw.get<bool>("adapt_height_step", opt.adapt_height_step);
  opt.attraction_schedule = kw.get<std::vector<double>>("attraction_schedule", {});
  opt.fit_power = kw.get<double>("fit_power", opt.fit_power);
  opt.fit_power_weight = kw.get<double>("fit_power_weight", opt.fit_power_weight);
  opt.coarse_tolerance = kw.get<double>("coarse_tolerance", opt.coarse_tolerance);
  opt.polish_iterations = kw.get<int>("polish_iterations", opt.polish_iterations);
  opt.lead_in_window = kw.get<int>("lead_in_window", opt.lead_in_window);
  opt.fit_power_window = kw.get<int>("fit_power_window", opt.fit_power_window);
  opt.lead_in_subdivisions = kw.get<int>("lead_in_subdivisions", opt.lead_in_subdivisions);
  return opt;
}

// Where the optimisation starts, as `optimize` does: a deployed state (an equilibrium of its
// scene, at that scene's spacing factor), or a design deployed here with the defaults.
struct Start {
  core::Design design;
  std::optional<simulate::Model> model;
  simulate::Deviation deviation;
  std::string what;
};

Start optimisation_start(const py::object& input, int subdivisions, bool subdivisions_given) {
  if (py::isinstance<PyDeployment>(input)) {
    simulate::LoadedDeployment ld = input.cast<const PyDeployment&>().state;
    const std::string& src = input.cast<const PyDeployment&>().source;
    UMBRELLA_REQUIRE(!subdivisions_given || subdivisions == ld.model.options().edges_per_segment,
                     "--subdivisions: ", src, " is deployed with ", ld.model.options().edges_per_segment,
                     " edges per segment");
    Start s;
    {
      py::gil_scoped_release nogil;
      simulate::require_equilibrium(ld, src, "the optimisation");
    }
    s.design = simulate::design_for_scene(ld, src, "the height optimisation", /*allow_gravity=*/false);
    s.model.emplace(s.design, ld.model.options());
    s.model->set_state(ld.model.state());
    s.deviation = simulate::measure_deviation(*s.model, simulate::TargetSurface(s.design.target));
    s.what = "deployed state";
    return s;
  }
  UMBRELLA_REQUIRE(py::isinstance<PyDesign>(input), "optimize: expected a Deployment or a Design");
  Start s;
  s.design = input.cast<const PyDesign&>().design;
  simulate::DeploymentOptions dep;
  dep.model.edges_per_segment = subdivisions;
  s.model.emplace(s.design, dep.model);
  simulate::DeploymentReport before;
  {
    py::gil_scoped_release nogil;
    before = simulate::deploy(*s.model, dep);
  }
  if (!before.converged)
    throw SolverFailure(str_cat("deployment of the input did not converge: ", before.reason),
                        simulate::deployment_report_to_json(before));
  s.deviation = before.deviation;
  s.what = "design deployed with the defaults";
  return s;
}

py::tuple optimize(const py::object& input, const py::kwargs& kwargs) {
  Kwargs kw("optimize", kwargs);
  design::OptimizationOptions opt = optimization_options(kw);
  const bool subdivisions_given = kw.has("subdivisions");
  const int subdivisions = kw.get<int>("subdivisions", 10);
  const auto progress = std::make_shared<Callback>(kw.raw("callback"));
  kw.finish();
  opt.on_iteration = [progress](const design::IterationRecord& r) {
    progress->call_made([&r] { return record_dict(r); });
  };
  opt.validate();
  const Start start = optimisation_start(input, subdivisions, subdivisions_given);
  design::OptimizationReport rep;
  double threshold_n = 0;
  {
    py::gil_scoped_release nogil;
    std::unique_ptr<design::HeightOptimizer> hopt;
    rep = design::optimize_heights(*start.model, opt, &hopt);
    threshold_n = hopt->force_threshold() * std::pow(start.model->length_scale(), 2);
  }
  nlohmann::json j = {
      {"format", "umbrella-fab/optimize-report"},
      {"version", 1},
      {"units", "mm"},
      {"algorithm", design::to_string(opt.algorithm)},
      {"objective", opt.force_weight > 0 ? "fit,energy,force" : "fit,energy"},
      {"weights", {{"fit", opt.fit_weight}, {"energy", opt.energy_weight}, {"force", opt.force_weight}}},
      {"force_threshold_n", threshold_n},
      {"single_height", opt.single_height},
      {"attraction_schedule", opt.attraction_schedule},
      {"max_iterations", opt.max_iterations},
      {"start", start.what},
      {"deviation_before", design::deviation_to_json(start.deviation)}};
  j.update(design::optimization_report_to_json(rep));
  PyDesign out{design::design_with_heights(start.design, rep.top_mm, rep.bottom_mm), nullptr};
  return py::make_tuple(py::cast(std::move(out)), to_python(j));
}

}  // namespace

void bind_optimize(py::module_& m) {
  m.def(
      "optimize", &optimize, py::arg("start"),
      "Optimises the top and bottom height of every umbrella (paper §5.2) from a Deployment (an equilibrium "
      "of its scene, at its spacing factor) or a Design (deployed first with the defaults). Options: "
      "fit_weight (1e6), energy_weight (1), force_weight (0: off), force_threshold (N; None: automatic), "
      "single_height, algorithm (lbfgs, mma, slsqp, tnewton, newton-cg), max_iterations (100: the cap), "
      "converge_window (10; 0: off), converge_objective (0.03), converge_deviation (0.01) (the stopping "
      "rule: the report's status CONVERGED and stop_reason), ftol, xtol, "
      "equilibrium_iterations, max_height_step, adapt_height_step (True), attraction_schedule, fit_power (2: "
      "off; 4..32: a last stage "
      "for the maximum deviation) and fit_power_weight (1e8), lead_in_window (5) and fit_power_window (6) "
      "(the stages before it and it stop once the best max deviation is flat over that many iterations), "
      "coarse_tolerance (0: off; multi-fidelity) and polish_iterations (3), lead_in_subdivisions (0: off; "
      "the least-squares stages on a cheaper rod model, the last stage on the full one), subdivisions "
      "(Design start); "
      "callback(record) once per accepted iteration. Returns (Design, report dict). The optimised design "
      "is not validated here: deploy it (as run's validate stage does).");
}

}  // namespace umbrella::python
