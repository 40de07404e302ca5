#pragma once
// Conversions between the library's types and Python's: JSON documents <-> dicts and lists,
// point lists <-> NumPy arrays (mm), meshes given as a file or as (vertices, faces) arrays, and the
// errors the library throws <-> Python exceptions.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::python {

namespace py = pybind11;

/// A JSON value as the Python value json.loads would give.
py::object to_python(const nlohmann::json& j);
/// A Python value (dict, list, tuple, str, bool, int, float, None, NumPy scalars) as JSON; throws
/// InvalidInput naming `where` for anything else.
nlohmann::json to_json(const py::handle& o, const std::string& where);

/// An (n, 3) float64 array copied from the points.
py::array_t<double> points_array(const std::vector<core::Vec3>& points, double scale = 1.0);
/// An (n, 3) float64 array that views `points` without a copy (Vec3 is three packed doubles);
/// `owner` keeps them alive and the array is read-only.
py::array_t<double> points_view(const std::vector<core::Vec3>& points, py::handle owner);
/// (n, 3) points from anything NumPy reads as such; `what` names the argument in errors.
std::vector<core::Vec3> points_from_python(const py::handle& o, const std::string& what);

/// A path given as str or os.PathLike, as a string.
bool is_path(const py::handle& o);
std::string path_string(const py::handle& o);

/// A triangle mesh from a file (str / os.PathLike, read in `units` or as its format says) or from a
/// (vertices (n, 3), faces (m, 3)) pair in mm.
core::TriangleMesh mesh_from_python(const py::handle& o, const std::string& units, const std::string& what);
/// (vertices (n, 3) float64, faces (m, 3) int32) copies.
py::tuple mesh_to_python(const core::TriangleMesh& m);

/// Registers the exception classes (umbrella_fab.SolverError) and the translators:
/// InvalidInput, GeometryError -> ValueError; IoError -> OSError; SolverError -> SolverError.
void register_errors(py::module_& m);

/// A solve that did not converge: the message the CLI prints and the report it writes.
struct SolverFailure : std::runtime_error {
  SolverFailure(const std::string& message, nlohmann::json report)
      : std::runtime_error(message), report(std::move(report)) {}
  nlohmann::json report;
};

/// Keeps an optional Python progress callback and the interpreter's signals reachable from a
/// solve that runs without the GIL: call() re-acquires the GIL, raises KeyboardInterrupt on
/// Ctrl-C and calls the callback (a Python exception stops the solve and propagates).
class Callback {
 public:
  explicit Callback(py::object f) : f_(std::move(f)) {}
  template <typename... Args>
  void call(Args&&... args) const {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (!f_.is_none()) f_(std::forward<Args>(args)...);
  }
  /// The same with one argument made by `make()` under the GIL (a dict of a progress record).
  template <typename Make>
  void call_made(Make make) const {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (!f_.is_none()) f_(make());
  }

 private:
  py::object f_;
};

// The parts of the module, one file each.
void bind_design(py::module_& m);
void bind_deploy(py::module_& m);
void bind_optimize(py::module_& m);
void bind_fab(py::module_& m);
void bind_validate(py::module_& m);

}  // namespace umbrella::python

namespace umbrella::python {

/// Keyword options of a call, read one by one; finish() refuses the ones nobody asked for, as
/// Python does for an unexpected keyword argument (TypeError).
class Kwargs {
 public:
  Kwargs(std::string function, py::dict kwargs) : function_(std::move(function)), kw_(std::move(kwargs)) {}
  bool has(const char* name) const { return kw_.contains(name) && !kw_[name].is_none(); }
  py::object raw(const char* name) {
    used_.push_back(name);
    return kw_.contains(name) ? py::reinterpret_borrow<py::object>(kw_[name]) : py::none();
  }
  /// The option's value, or `fallback` when it is absent or None.
  template <typename T>
  T get(const char* name, T fallback) {
    py::object v = raw(name);
    if (v.is_none()) return fallback;
    try {
      return v.cast<T>();
    } catch (const py::cast_error&) {
      throw py::type_error(function_ + "(): " + name + ": " + py::repr(v).cast<std::string>() +
                           " has the wrong type");
    }
  }
  void finish() const {
    for (auto item : kw_) {
      const std::string key = item.first.cast<std::string>();
      bool known = false;
      for (const auto& u : used_) known = known || u == key;
      if (!known) throw py::type_error(function_ + "() got an unexpected keyword argument '" + key + "'");
    }
  }

 private:
  std::string function_;
  py::dict kw_;
  std::vector<std::string> used_;
};

}  // namespace umbrella::python
