// umbrella_fab.export and layout: the `export` and `layout` subcommands as calls.
#include <cmath>
#include <filesystem>

#include "convert.hpp"
#include "deploy_bindings.hpp"
#include "design_bindings.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/json_text.hpp"
#include "umbrella/fab/cnc/gcode.hpp"
#include "umbrella/fab/exporter.hpp"
#include "umbrella/fab/layout/bed_layout.hpp"
#include "umbrella/fab/layout/layout.hpp"
#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/fab/parts/process_profile.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella/io/step_solid.hpp"

namespace umbrella::python {
namespace {

// A Design as it is, or a Deployment as `export` reads a deployed state: its equilibrium's design
// with the separation of its scene (what the spacers hold).
core::Design design_argument(const py::object& o, const char* use) {
  if (py::isinstance<PyDesign>(o)) return o.cast<const PyDesign&>().design;
  if (py::isinstance<PyDeployment>(o)) {
    const PyDeployment& d = o.cast<const PyDeployment&>();
    simulate::LoadedDeployment state = d.state;
    simulate::require_equilibrium(state, d.source, "its spacers");
    return simulate::design_for_scene(state, d.source, use, /*allow_gravity=*/true);
  }
  UMBRELLA_REQUIRE(is_path(o), use, ": expected a Design, a Deployment or a design file");
  return core::read_design(path_string(o));
}

std::string optional_path(Kwargs& kw, const char* name) {
  const py::object v = kw.raw(name);
  return v.is_none() ? std::string() : path_string(v);
}

py::dict export_design(const py::object& design_arg, const std::string& process, const py::kwargs& kwargs) {
  Kwargs kw("export", kwargs);
  fab::ExportOptions ex;
  ex.step_path = optional_path(kw, "step");
  ex.stl_path = optional_path(kw, "stl");
  ex.split_stl = kw.get<bool>("split", false);
  ex.threemf_path = optional_path(kw, "threemf");
  ex.fuse = kw.get<bool>("fuse", false);
  ex.one_piece.fuse.fuzzy_mm = kw.get<double>("fuzzy", ex.one_piece.fuse.fuzzy_mm);
  ex.spacers_stl_path = optional_path(kw, "spacers");
  ex.dxf_dir = optional_path(kw, "dxf_dir");
  ex.dxf_version = io::parse_dxf_version(kw.get<std::string>("dxf_version", "r12"));
  ex.gcode_dir = optional_path(kw, "gcode_dir");
  ex.gcode_dialect = fab::parse_gcode_dialect(kw.get<std::string>("gcode_dialect", "grbl"));
  ex.bom_csv_path = optional_path(kw, "bom");
  ex.step.schema = kw.get<std::string>("schema", ex.step.schema);
  const double linear = kw.get<double>("linear_deflection", -1),
               angular = kw.get<double>("angular_deflection", -1);
  kw.finish();
  io::silence_occt_messages();
  const core::Design d = design_argument(design_arg, "export");
  fab::ProcessProfile prof = fab::load_profile(process);
  if (linear >= 0) prof.mesh.linear_deflection_mm = linear;
  if (angular >= 0) prof.mesh.angular_deflection_rad = angular;
  prof.validate();
  fab::ExportReport rep;
  {
    py::gil_scoped_release nogil;
    rep = fab::export_design(d, prof, ex);
  }
  return to_python(rep.to_json());
}

// Sizes and angles as Python numbers: sheet=(w, h) and bed=(w, d, h) in mm, rotations=[deg, ...] or
// "free" (every 15 degrees, as the CLI's --rotations free). The CLI parses its text forms in cli/.
std::vector<double> numbers_argument(const py::object& v, const char* name, std::vector<double> fallback,
                                     std::size_t count) {
  if (v.is_none()) return fallback;
  std::vector<double> out;
  try {
    out = v.cast<std::vector<double>>();
  } catch (const py::cast_error&) {
    throw InvalidInput(
        str_cat("layout(): ", name, ": ", py::repr(v).cast<std::string>(), " is not a sequence of numbers"));
  }
  UMBRELLA_REQUIRE(count == 0 || out.size() == count, "layout(): ", name, ": needs ", count, " numbers, got ",
                   out.size());
  for (double x : out) UMBRELLA_REQUIRE(std::isfinite(x), "layout(): ", name, ": a number is not finite");
  return out;
}

std::vector<double> rotations_argument(Kwargs& kw) {
  const py::object v = kw.raw("rotations");
  if (py::isinstance<py::str>(v)) {
    const std::string text = v.cast<std::string>();
    UMBRELLA_REQUIRE(text == "free", "layout(): rotations: '", text,
                     "' is not a list of angles in degrees or \"free\"");
    std::vector<double> all;
    for (int k = 0; k < 24; ++k) all.push_back(15.0 * k);
    return all;
  }
  return numbers_argument(v, "rotations", {0, 90, 180, 270}, 0);
}

py::dict layout(const py::object& design_arg, const py::object& output, const std::string& process,
                const py::kwargs& kwargs) {
  Kwargs kw("layout", kwargs);
  const fab::ProcessProfile prof = fab::load_profile(process);
  const bool sls = prof.process == fab::Process::Sls;
  // Options of the other process are refused rather than silently ignored, as by `layout`.
  for (const char* name :
       sls ? std::vector<const char*>{"sheet", "spacing", "seed", "gcode"}
           : std::vector<const char*>{"bed", "gap", "copies", "keep_orientation", "spacers"})
    UMBRELLA_REQUIRE(!kw.has(name), name, ": only for ", sls ? "cnc" : "sls", " profiles (process ",
                     prof.name, " is ", fab::to_string(prof.process), ")");
  const std::string dir = path_string(output);
  const std::vector<double> rotations = rotations_argument(kw);
  const double margin = kw.get<double>("margin", -1), accuracy = kw.get<double>("accuracy", 0.3);
  const core::Design d = design_argument(design_arg, "layout");
  if (sls) {
    fab::BedOptions opt;
    if (kw.has("bed")) {
      const auto size = numbers_argument(kw.raw("bed"), "bed", {}, 3);
      opt.width_mm = size[0];
      opt.depth_mm = size[1];
      opt.height_mm = size[2];
    }
    opt.gap_mm = kw.get<double>("gap", -1);
    opt.margin_mm = margin == -1 ? 0.0 : margin;
    opt.copies = kw.get<int>("copies", 1);
    opt.rotations_deg = rotations;
    opt.lay_flat = !kw.get<bool>("keep_orientation", false);
    opt.spacers = kw.get<bool>("spacers", true);
    opt.accuracy = accuracy;
    kw.finish();
    opt.validate();
    fab::BedLayout bl;
    {
      py::gil_scoped_release nogil;
      const fab::PartSet parts = fab::build_parts(d, prof);
      bl = fab::arrange_sls_bed(parts, prof, opt);
      fab::write_bed_layout(parts, prof, bl, dir);
    }
    return to_python(fab::bed_layout_to_json(bl));
  }
  fab::LayoutOptions opt;
  const auto size = numbers_argument(kw.raw("sheet"), "sheet", {1000, 600}, 2);
  opt.sheet_width_mm = size[0];
  opt.sheet_height_mm = size[1];
  opt.margin_mm = margin;
  opt.spacing_mm = kw.get<double>("spacing", -1);
  opt.rotations_deg = rotations;
  opt.seed = kw.get<unsigned>("seed", 0);
  opt.accuracy = accuracy;
  const py::object gcode = kw.raw("gcode");
  const fab::GcodeDialect dialect = fab::parse_gcode_dialect(kw.get<std::string>("gcode_dialect", "grbl"));
  kw.finish();
  opt.validate();
  const std::string gcode_dir = gcode.is_none() ? std::string() : path_string(gcode);
  {
    py::gil_scoped_release nogil;
    const fab::PartSet parts = fab::build_parts(d, prof);
    fab::LayoutReport rep = fab::nest_cnc_sheets(parts, prof, opt);
    if (!gcode_dir.empty()) fab::write_layout_gcode(parts, prof, rep, gcode_dir, dialect);
    fab::write_layout(parts, prof, rep, dir);
  }
  return to_python(core::read_json_file((std::filesystem::path(dir) / "layout.json").string()));
}

}  // namespace

void bind_fab(py::module_& m) {
  m.def(
      "export", &export_design, py::arg("design"), py::arg("process") = "sls-pa12",
      "Writes fabrication files of a Design (or of a Deployment: its spacers hold the separation of its "
      "scene), as `export`: step, stl, split, threemf, fuse, fuzzy, spacers, dxf_dir, dxf_version, "
      "gcode_dir, "
      "gcode_dialect, bom, schema, linear_deflection, angular_deflection (paths in, mm). Returns the export "
      "report (dict).");
  m.def("layout", &layout, py::arg("design"), py::arg("output"), py::arg("process") = "cnc-pp-pmma",
        "Nests the parts on CNC sheets (sheet=(w, h) mm, margin, spacing, rotations=[deg, ...] or 'free', "
        "seed, accuracy, gcode, gcode_dialect) "
        "or arranges copies in an SLS bed (bed=(w, d, h) mm, gap, margin, copies, keep_orientation, spacers, "
        "rotations, "
        "accuracy), writing into the folder `output` as `layout`. Returns layout.json / bed.json as a dict.");
}

}  // namespace umbrella::python
