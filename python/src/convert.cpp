// Conversions between library and Python types (see convert.hpp).
#include "convert.hpp"

#include <cstring>

#include "umbrella/core/error.hpp"
#include "umbrella/io/mesh_io.hpp"

namespace umbrella::python {

py::object to_python(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(j.get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& v : j) l.append(to_python(v));
      return std::move(l);
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = to_python(it.value());
      return std::move(d);
    }
    default:
      return py::none();  // binary and discarded values never occur in our documents
  }
}

nlohmann::json to_json(const py::handle& o, const std::string& where) {
  if (o.is_none()) return nullptr;
  // bool before int: True is an int in Python.
  if (py::isinstance<py::bool_>(o)) return o.cast<bool>();
  if (py::isinstance<py::int_>(o)) return o.cast<std::int64_t>();
  if (py::isinstance<py::float_>(o)) return o.cast<double>();
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  if (py::isinstance<py::dict>(o)) {
    nlohmann::json j = nlohmann::json::object();
    for (auto item : o.cast<py::dict>()) {
      UMBRELLA_REQUIRE(py::isinstance<py::str>(item.first), where, ": keys must be strings");
      const std::string key = item.first.cast<std::string>();
      j[key] = to_json(item.second, where.empty() ? key : where + "." + key);
    }
    return j;
  }
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o) || py::isinstance<py::array>(o)) {
    nlohmann::json j = nlohmann::json::array();
    std::size_t i = 0;
    for (auto v : o) j.push_back(to_json(v, str_cat(where, "[", i++, "]")));
    return j;
  }
  // NumPy scalars (numpy.int64, numpy.bool_, ...) are not Python ints.
  if (py::hasattr(o, "dtype") && py::hasattr(o, "item")) return to_json(o.attr("item")(), where);
  throw InvalidInput(str_cat(where, ": ", py::str(py::type::of(o).attr("__name__")).cast<std::string>(),
                             " is not a JSON value"));
}

py::array_t<double> points_array(const std::vector<core::Vec3>& points, double scale) {
  py::array_t<double> a({static_cast<py::ssize_t>(points.size()), py::ssize_t{3}});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 3; ++k) w(static_cast<py::ssize_t>(i), k) = scale * points[i][k];
  return a;
}

py::array_t<double> points_view(const std::vector<core::Vec3>& points, py::handle owner) {
  static_assert(sizeof(core::Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  py::array_t<double> a(
      {static_cast<py::ssize_t>(points.size()), py::ssize_t{3}},
      {static_cast<py::ssize_t>(sizeof(core::Vec3)), static_cast<py::ssize_t>(sizeof(double))},
      points.empty() ? nullptr : points.front().data(), owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

std::vector<core::Vec3> points_from_python(const py::handle& o, const std::string& what) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(o);
  } catch (const py::error_already_set&) {
  }
  UMBRELLA_REQUIRE(a && a.ndim() == 2 && a.shape(1) == 3, what, ": expected an (n, 3) array of points in mm");
  std::vector<core::Vec3> p(static_cast<std::size_t>(a.shape(0)));
  if (!p.empty()) std::memcpy(p.front().data(), a.data(), p.size() * sizeof(core::Vec3));
  for (std::size_t i = 0; i < p.size(); ++i)
    UMBRELLA_REQUIRE(p[i].allFinite(), what, ": point ", i, " is not finite");
  return p;
}

bool is_path(const py::handle& o) {
  return py::isinstance<py::str>(o) || py::hasattr(o, "__fspath__");
}

std::string path_string(const py::handle& o) {
  return py::str(py::module_::import("os").attr("fspath")(o)).cast<std::string>();
}

core::TriangleMesh mesh_from_python(const py::handle& o, const std::string& units, const std::string& what) {
  if (is_path(o))
    return io::read_triangle_mesh(path_string(o), units.empty() ? io::kAutoUnits : io::units_to_mm(units));
  UMBRELLA_REQUIRE(py::isinstance<py::tuple>(o) || py::isinstance<py::list>(o), what,
                   ": expected a mesh file or a (vertices, faces) pair");
  const py::sequence s = o.cast<py::sequence>();
  UMBRELLA_REQUIRE(s.size() == 2, what, ": expected a (vertices, faces) pair, got ", s.size(), " items");
  core::TriangleMesh m;
  m.vertices = points_from_python(s[0], what + " vertices");
  const double scale = units.empty() ? 1.0 : io::units_to_mm(units);
  for (auto& v : m.vertices) v *= scale;
  py::array_t<long long, py::array::c_style | py::array::forcecast> f;
  try {
    f = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(s[1]);
  } catch (const py::error_already_set&) {
  }
  UMBRELLA_REQUIRE(f && f.ndim() == 2 && f.shape(1) == 3, what,
                   " faces: expected an (m, 3) array of vertex indices");
  const auto r = f.unchecked<2>();
  m.faces.resize(static_cast<std::size_t>(f.shape(0)));
  for (py::ssize_t i = 0; i < f.shape(0); ++i)
    for (int k = 0; k < 3; ++k) {
      const long long v = r(i, k);
      UMBRELLA_REQUIRE(v >= 0 && v < static_cast<long long>(m.vertices.size()), what, " faces[", i,
                       "]: vertex ", v, " out of range (", m.vertices.size(), " vertices)");
      m.faces[static_cast<std::size_t>(i)][k] = static_cast<int>(v);
    }
  UMBRELLA_REQUIRE(!m.empty(), what, ": the mesh has no triangles");
  return m;
}

py::tuple mesh_to_python(const core::TriangleMesh& m) {
  py::array_t<int> f({static_cast<py::ssize_t>(m.faces.size()), py::ssize_t{3}});
  auto w = f.mutable_unchecked<2>();
  for (std::size_t i = 0; i < m.faces.size(); ++i)
    for (int k = 0; k < 3; ++k) w(static_cast<py::ssize_t>(i), k) = m.faces[i][k];
  return py::make_tuple(points_array(m.vertices), f);
}

void register_errors(py::module_& m) {
  // SolverError(RuntimeError) with a `report` attribute: the deployment or optimisation report
  // (a dict) when there is one, None otherwise.
  static py::handle solver_error =
      PyErr_NewExceptionWithDoc("umbrella_fab.SolverError",
                                "A solver did not converge (the CLI's exit code 3). `report` holds the "
                                "report of the solve (a dict) when there is one.",
                                PyExc_RuntimeError, nullptr);
  m.attr("SolverError") = solver_error;
  py::register_exception_translator([](std::exception_ptr p) {
    auto raise_solver = [](const char* message, const nlohmann::json& report) {
      py::object e = py::reinterpret_borrow<py::object>(solver_error)(message);
      e.attr("report") = report.is_null() ? py::none() : to_python(report);
      PyErr_SetObject(solver_error.ptr(), e.ptr());
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const SolverFailure& e) {
      raise_solver(e.what(), e.report);
    } catch (const SolverError& e) {
      raise_solver(e.what(), nullptr);
    } catch (const InvalidInput& e) {  // GeometryError too
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const IoError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const Error& e) {
      PyErr_SetString(PyExc_RuntimeError, (std::string("internal error: ") + e.what()).c_str());
    }
  });
}

}  // namespace umbrella::python
