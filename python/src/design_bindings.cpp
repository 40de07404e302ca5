// umbrella_fab.Design: load / save, import_reference, from_target, the design as NumPy arrays.
#include <filesystem>

#include "convert.hpp"
#include "design_bindings.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/design_summary.hpp"
#include "umbrella/design/flat_svg.hpp"
#include "umbrella/design/optimization.hpp"
#include "umbrella/design/reference_import.hpp"

namespace umbrella::python {
namespace {

// A read-only (n, cols) view of `cols` consecutive fields of every element of a vector of structs
// (joint positions, umbrella heights, segment joints): no copy, the Design object stays alive.
template <typename Scalar, typename Element, typename Field>
py::array_t<Scalar> field_view(const std::vector<Element>& v, const Field* (*first)(const Element&), int cols,
                               py::handle owner) {
  const Scalar* base = v.empty() ? nullptr : reinterpret_cast<const Scalar*>(first(v.front()));
  py::array_t<Scalar> a({static_cast<py::ssize_t>(v.size()), static_cast<py::ssize_t>(cols)},
                        {static_cast<py::ssize_t>(sizeof(Element)), static_cast<py::ssize_t>(sizeof(Scalar))},
                        base, owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

core::Vec2 parse_offset(const py::object& o) {
  std::vector<double> v;
  try {
    v = o.cast<std::vector<double>>();
  } catch (const py::cast_error&) {
  }
  UMBRELLA_REQUIRE(v.size() == 2, "offset: expected (x, y) in mm, e.g. (5, -2.5)");
  return {v[0], v[1]};
}

// The `design` subcommand's options, by the same names (without the leading dashes).
design::DesignOptions design_options(Kwargs& kw) {
  design::DesignOptions opt;
  opt.name = kw.get<std::string>("name", "design");
  opt.params.plate_edge = kw.get<double>("plate_edge", opt.params.plate_edge);
  opt.params.thickness = kw.get<double>("thickness", opt.params.thickness);
  opt.params.width = kw.get<double>("width", opt.params.width);
  opt.params.target_spacing_factor = kw.get<double>("spacing_factor", opt.params.target_spacing_factor);
  opt.params.min_height = kw.get<double>("min_height", opt.params.min_height);
  opt.params.pivots = kw.get<bool>("pivots", opt.params.pivots);
  if (kw.has("cells")) opt.grid.cells_across = kw.get<int>("cells", 0);
  if (kw.has("cell_size")) opt.grid.cell_size = kw.get<double>("cell_size", 0);
  opt.grid.rotation_deg = kw.get<double>("rotation", 0.0);
  if (kw.has("offset")) opt.grid.offset = parse_offset(kw.raw("offset"));
  const std::string anchor = kw.get<std::string>("anchor", "vertex");
  if (anchor == "cell")
    opt.grid.anchor = design::GridOptions::Anchor::Cell;
  else if (anchor != "vertex")
    throw InvalidInput(str_cat("--anchor \"", anchor, "\": expected vertex or cell"));
  const std::string clip = kw.get<std::string>("clip", "corners");
  if (clip == "centroid")
    opt.grid.clip = design::GridOptions::Clip::Centroid;
  else if (clip != "corners")
    throw InvalidInput(str_cat("--clip \"", clip, "\": expected corners or centroid"));
  opt.flatten.method = design::flatten_method_from_string(kw.get<std::string>("flatten", "bff"));
  opt.boundary_arms = design::boundary_arms_from_string(kw.get<std::string>("boundary_arms", "drop"));
  opt.scale_policy = design::scale_policy_from_string(kw.get<std::string>("scale_policy", "fit-min-height"));
  return opt;
}

PyDesign from_target(const py::object& target, const py::kwargs& kwargs) {
  Kwargs kw("Design.from_target", kwargs);
  const std::string units = kw.get<std::string>("units", "");
  design::DesignOptions opt = design_options(kw);
  kw.finish();
  const std::string what = is_path(target) ? path_string(target) : "target";
  core::TriangleMesh mesh;
  const bool design_file =
      is_path(target) && (what.size() > 5 && (what.rfind(".json") == what.size() - 5 ||
                                              what.rfind(".json.gz") == what.size() - 8));
  if (design_file) {  // as `design`: a design file's target surface
    mesh = core::read_design(what).target;
    UMBRELLA_REQUIRE(!mesh.empty(), what, ": the design has no target surface");
  } else {
    mesh = mesh_from_python(target, units, what);
  }
  auto r = std::make_shared<design::DesignResult>();
  {
    py::gil_scoped_release nogil;
    try {
      *r = design::design_from_target(mesh, opt);
    } catch (const GeometryError& e) {
      throw GeometryError(str_cat(what, ": ", e.what()));
    }
  }
  if (is_path(target)) r->design.source.file = std::filesystem::path(what).filename().string();
  return {r->design, r};
}

}  // namespace

void bind_design(py::module_& m) {
  py::class_<PyDesign>(
      m, "Design", "An umbrella design (topology, rest geometry, heights, target surface); lengths in mm.")
      .def_static(
          "load",
          [](const py::object& path) {
            return PyDesign{core::read_design(path_string(path)), nullptr};
          },
          py::arg("path"), "Reads a design file (umbrella-fab/design JSON, optionally gzipped).")
      .def_static(
          "import_reference",
          [](const py::object& path) {
            return PyDesign{design::import_reference_file(path_string(path)), nullptr};
          },
          py::arg("path"), "Converts one of the authors' designs (JSON or JSON.gz, normalised units) to mm.")
      .def_static(
          "from_target", &from_target, py::arg("target"),
          "Designs an umbrella mesh for a target surface (a mesh file, a design file's target, or a "
          "(vertices, faces) pair in mm). Options as the `design` subcommand: units, cells, cell_size, "
          "rotation, offset, anchor, clip, boundary_arms, plate_edge, thickness, width, spacing_factor, "
          "min_height, pivots, scale_policy, flatten, name.")
      .def_static(
          "from_json",
          [](const py::object& doc) {
            return PyDesign{core::design_from_json(to_json(doc, "")), nullptr};
          },
          py::arg("document"), "A design from its JSON document (a dict).")
      .def(
          "save",
          [](const PyDesign& d, const py::object& path) { core::write_design(d.design, path_string(path)); },
          py::arg("path"), "Writes the design file (atomically).")
      .def("to_json", [](const PyDesign& d) { return to_python(core::design_to_json(d.design)); })
      .def(
          "with_heights",
          [](const PyDesign& d, const py::object& heights) {
            const py::array_t<double, py::array::c_style | py::array::forcecast> h =
                py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(heights);
            UMBRELLA_REQUIRE(h && h.ndim() == 2 && h.shape(1) == 2 &&
                                 h.shape(0) == static_cast<py::ssize_t>(d.design.umbrellas.size()),
                             "heights: expected an (", d.design.umbrellas.size(),
                             ", 2) array of (top, bottom) in mm");
            std::vector<double> top, bottom;
            for (py::ssize_t u = 0; u < h.shape(0); ++u) {
              top.push_back(h.at(u, 0));
              bottom.push_back(h.at(u, 1));
            }
            return PyDesign{design::design_with_heights(d.design, top, bottom), nullptr};
          },
          py::arg("heights"), "A copy with other (top, bottom) heights per umbrella, mm.")
      .def_property_readonly("name", [](const PyDesign& d) { return d.design.name; })
      .def_property_readonly(
          "joints",
          [](py::object self) {
            const auto& d = self.cast<const PyDesign&>().design;
            return field_view<double>(
                d.joints, +[](const core::Joint& j) { return j.position.data(); }, 3, self);
          },
          "Rest joint positions, (joints, 3) mm (a read-only view).")
      .def_property_readonly("joint_kinds",
                             [](const PyDesign& d) {
                               py::list l;
                               for (const auto& j : d.design.joints) l.append(core::to_string(j.kind));
                               return l;
                             })
      .def_property_readonly(
          "segments",
          [](py::object self) {
            const auto& d = self.cast<const PyDesign&>().design;
            return field_view<int>(
                d.segments, +[](const core::Segment& s) { return s.joints.data(); }, 2, self);
          },
          "Start and end joint of every rod segment, (segments, 2) (a read-only view).")
      .def_property_readonly(
          "umbrellas",
          [](py::object self) {
            const auto& d = self.cast<const PyDesign&>().design;
            static_assert(sizeof(int) == sizeof(d.umbrellas.front().top_joint));
            UMBRELLA_ASSERT(d.umbrellas.empty() ||
                            &d.umbrellas[0].bottom_joint == &d.umbrellas[0].top_joint + 1);
            return field_view<int>(
                d.umbrellas, +[](const core::Umbrella& u) { return &u.top_joint; }, 2, self);
          },
          "Top and bottom plate-centre joint of every umbrella, (umbrellas, 2) (a read-only view).")
      .def_property_readonly(
          "heights",
          [](py::object self) {
            const auto& d = self.cast<const PyDesign&>().design;
            UMBRELLA_ASSERT(d.umbrellas.empty() ||
                            &d.umbrellas[0].bottom_height == &d.umbrellas[0].top_height + 1);
            return field_view<double>(
                d.umbrellas, +[](const core::Umbrella& u) { return &u.top_height; }, 2, self);
          },
          "Top and bottom height of every umbrella, (umbrellas, 2) mm (a read-only view; with_heights "
          "makes a changed copy).")
      .def_property_readonly(
          "scale_factors",
          [](const PyDesign& d) {
            py::array_t<double> a(static_cast<py::ssize_t>(d.design.umbrellas.size()));
            for (std::size_t u = 0; u < d.design.umbrellas.size(); ++u)
              a.mutable_at(static_cast<py::ssize_t>(u)) = d.design.umbrellas[u].scale_factor;
            return a;
          },
          "Conformal scale factor of every umbrella.")
      .def_property_readonly(
          "target", [](const PyDesign& d) { return mesh_to_python(d.design.target); },
          "The target surface as (vertices (n, 3) mm, faces (m, 3)).")
      .def_property_readonly(
          "target_bbox_diagonal", [](const PyDesign& d) { return d.design.target_bbox_diagonal(); },
          "Diagonal of the target's bounding box, mm (the deviations' denominator).")
      .def_property_readonly(
          "params", [](const PyDesign& d) { return to_python(core::design_to_json(d.design)["params"]); })
      .def_property_readonly(
          "summary",
          [](const PyDesign& d) -> py::object {
            if (!d.origin) return py::none();
            return to_python(design::design_summary_json(*d.origin));
          },
          "For a design made by from_target: the `design --summary` document (dict); None otherwise.")
      .def(
          "write_flat_svg",
          [](const PyDesign& d, const py::object& path) {
            UMBRELLA_REQUIRE(d.origin,
                             "write_flat_svg: only a design made by Design.from_target has a flat map");
            design::write_flat_svg(path_string(path), *d.origin);
          },
          py::arg("path"), "Plots the flattened surface, grid and scale factors (SVG, mm).")
      .def("__repr__", [](const PyDesign& d) {
        return str_cat("<umbrella_fab.Design '", d.design.name, "': ", d.design.umbrellas.size(),
                       " umbrellas, ", d.design.joints.size(), " joints, ", d.design.segments.size(),
                       " segments>");
      });
}

}  // namespace umbrella::python
