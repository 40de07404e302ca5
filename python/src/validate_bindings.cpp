// umbrella_fab.validate: the `validate` subcommand (a scan against the target or the simulated
// shape) as a call. Its own file: point_cloud_io.hpp and the exporter's headers both define io::Rgb.
#include "convert.hpp"
#include "deploy_bindings.hpp"
#include "design_bindings.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/scan/scan_validation.hpp"
#include "umbrella/io/point_cloud_io.hpp"
#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::python {
namespace {

std::vector<double> numbers(const py::object& o, std::size_t count, const char* option) {
  std::vector<double> v;
  try {
    v = o.cast<std::vector<double>>();
  } catch (const py::cast_error&) {
  }
  UMBRELLA_REQUIRE(v.size() == count, "--", option, ": expected ", count, " numbers, got ",
                   py::repr(o).cast<std::string>());
  return v;
}

py::dict validate(const py::object& scan_arg, const py::object& target, const py::kwargs& kwargs) {
  Kwargs kw("validate", kwargs);
  fab::ScanValidationOptions opt;
  opt.trim_fraction = kw.get<double>("trim", opt.trim_fraction);
  opt.tolerance_rel = kw.get<double>("tolerance", opt.tolerance_rel);
  opt.min_overlap = kw.get<double>("min_overlap", opt.min_overlap);
  opt.registration_points = kw.get<int>("registration_points", opt.registration_points);
  int sources = 0;
  const std::string scale = kw.get<std::string>("scale", "auto");
  UMBRELLA_REQUIRE(scale == "auto" || scale == "fixed", "--scale: \"", scale, "\" is not auto or fixed");
  if (scale == "fixed") {
    opt.scale.mode = fab::ScaleMode::Fixed;
    ++sources;
  }
  if (kw.has("known_distance")) {
    const auto v = numbers(kw.raw("known_distance"), 7, "known-distance");
    opt.scale.mode = fab::ScaleMode::KnownDistance;
    opt.scale.point_a = core::Vec3(v[0], v[1], v[2]);
    opt.scale.point_b = core::Vec3(v[3], v[4], v[5]);
    opt.scale.true_distance_mm = v[6];
    ++sources;
  }
  if (kw.has("known_dimension")) {
    const auto v = numbers(kw.raw("known_dimension"), 2, "known-dimension");
    opt.scale.mode = fab::ScaleMode::KnownDimension;
    opt.scale.scan_length = v[0];
    opt.scale.model_length_mm = v[1];
    ++sources;
  }
  UMBRELLA_REQUIRE(sources <= 1, "give at most one of scale=\"fixed\", known_distance, known_dimension");
  const py::object heatmap = kw.raw("heatmap"), histogram = kw.raw("histogram");
  kw.finish();
  opt.validate();

  // The reference: a mesh (file or arrays), a Design's target or a Deployment's simulated shape.
  core::TriangleMesh mesh;
  std::string kind = "target", source;
  if (py::isinstance<PyDesign>(target)) {
    mesh = target.cast<const PyDesign&>().design.target;
    UMBRELLA_REQUIRE(!mesh.empty(), "validate: the design has no target surface");
    source = "design";
  } else if (py::isinstance<PyDeployment>(target)) {
    const PyDeployment& d = target.cast<const PyDeployment&>();
    simulate::LoadedDeployment state = d.state;
    simulate::require_equilibrium(state, d.source, "the comparison with the simulated shape");
    mesh = simulate::deployed_mesh(state.model);
    kind = "deployed";
    source = d.source;
  } else {
    UMBRELLA_REQUIRE(!target.is_none(), "validate: give target= (a mesh, a Design or a Deployment)");
    source = is_path(target) ? path_string(target) : "target";
    mesh = mesh_from_python(target, "", source);
  }
  std::vector<core::Vec3> scan;
  std::string scan_source = "points";
  if (is_path(scan_arg)) {
    scan_source = path_string(scan_arg);
    scan = io::read_point_cloud(scan_source).points;
  } else {
    scan = points_from_python(scan_arg, "scan");
  }
  fab::ScanValidationReport rep;
  {
    py::gil_scoped_release nogil;
    rep = fab::validate_scan(scan, mesh, opt);
  }
  if (!heatmap.is_none()) fab::write_heatmap(path_string(heatmap), rep);
  if (!histogram.is_none()) fab::write_histogram_svg(path_string(histogram), rep);
  nlohmann::json j = fab::to_json(rep);
  j["scan"] = scan_source;
  j["target_source"] = source;
  j["reference_kind"] = kind;
  return to_python(j);
}

}  // namespace

void bind_validate(py::module_& m) {
  m.def("validate", &validate, py::arg("scan"), py::arg("target") = py::none(),
        "Compares a scan (a point file or an (n, 3) array) with target: a mesh file, (vertices, faces), a "
        "Design's target surface or a Deployment's simulated shape, as `validate`. Options: scale (auto, "
        "fixed), known_distance (7 numbers), known_dimension (2), trim, tolerance, min_overlap, "
        "registration_points, heatmap, histogram (paths). Returns the report (dict).");
}

}  // namespace umbrella::python
