#pragma once
// A B-rep solid that crosses module boundaries without exposing OpenCASCADE (architecture.md:
// pimpl). Solids are built from 2.5-D descriptions in project types: a planar region (outer
// contour CCW, holes CW) placed by a Placement and extruded along the placement's z axis.
// All lengths are millimetres.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::io {

/// A closed polygon (the last point connects back to the first; do not repeat it).
struct Polygon2 {
  std::vector<core::Vec2> points;
};
/// A planar region: one outer contour (counter-clockwise) and holes (clockwise).
struct Region2 {
  Polygon2 outer;
  std::vector<Polygon2> holes;
};

/// Shoelace area; positive for counter-clockwise polygons, mm².
double signed_area(const Polygon2& p);
/// Area of a region: |outer| − Σ|holes|, mm².
double area(const Region2& r);

/// A rigid placement of a local 2-D sketch in 3-D: world = origin + x·x_axis + y·y_axis + z·z_axis,
/// with z_axis = x_axis × y_axis (right-handed; x_axis and y_axis orthonormal).
struct Placement {
  core::Vec3 origin = core::Vec3::Zero();
  core::Vec3 x_axis = core::Vec3::UnitX();
  core::Vec3 y_axis = core::Vec3::UnitY();
  core::Vec3 z_axis() const { return x_axis.cross(y_axis); }
  core::Vec3 to_world(const core::Vec2& p, double z) const {
    return origin + p.x() * x_axis + p.y() * y_axis + z * z_axis();
  }
};

class Solid {
 public:
  struct Impl;  ///< defined in export/src (holds a TopoDS_Shape)
  Solid();
  explicit Solid(std::shared_ptr<const Impl> impl);
  bool empty() const;
  /// Volume from OpenCASCADE's global properties, mm³.
  double volume() const;
  /// BRepCheck_Analyzer verdict: true when the shape is topologically and geometrically valid.
  bool valid() const;
  /// Number of TopoDS_Solid pieces in the shape.
  int solid_count() const;
  core::BoundingBox bounds() const;
  const Impl& impl() const;

 private:
  std::shared_ptr<const Impl> impl_;
};

/// Extrudes `region` from local z0 to z1 (z1 > z0) under `placement`. Throws GeometryError for
/// degenerate input (fewer than 3 points, zero area, z1 <= z0) naming `what`.
Solid extrude(const Region2& region, const Placement& placement, double z0, double z1,
              const std::string& what);
/// a minus the union of `tools` (BRepAlgoAPI_Cut). Throws GeometryError naming `what`.
Solid subtract(const Solid& a, const std::vector<Solid>& tools, const std::string& what);
/// All solids in one compound (no Boolean union): used for one-file exports.
Solid compound(const std::vector<Solid>& solids);

/// Removes OpenCASCADE's default console printer so that data-exchange statistics never reach
/// stdout (architecture.md, known quirks). Idempotent.
void silence_occt_messages();

}  // namespace umbrella::io
