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
  /// Number of TopoDS_Shell pieces (a solid with an internal void has two).
  int shell_count() const;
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

/// Settings of a Boolean union (fuse).
struct FuseOptions {
  /// BOPAlgo fuzzy value, mm (default 1e-4): boundaries closer than this are treated as
  /// coincident, so faces that touch up to round-off merge instead of leaving slivers. > 0.
  double fuzzy_mm = 1e-4;
  /// BOPAlgo_GlueShift (default off): a faster intersection phase, valid only when the arguments
  /// touch or overlap with coinciding faces but have no real face/face intersections.
  bool glue = false;
  /// Merge coplanar faces and collinear edges afterwards (ShapeUpgrade_UnifySameDomain; default on).
  bool unify = true;
  void validate() const;  ///< throws InvalidInput naming the field
};

/// One solid of a fused result.
struct FusedBody {
  Solid solid;
  int shells = 0;           ///< 1 unless the body encloses a void
  std::vector<int> inputs;  ///< indices of the input solids it contains
};

struct FuseResult {
  Solid shape;                    ///< the solid, or a compound of the bodies when there are several
  std::vector<FusedBody> bodies;  ///< one per TopoDS_Solid of the result
  int warnings = 0;               ///< warnings the Boolean algorithm reported
  double seconds_fuse = 0, seconds_unify = 0, seconds_check = 0;
};

/// Boolean union of `solids` (BRepAlgoAPI_Fuse, sequential, fuzzy), then
/// ShapeUpgrade_UnifySameDomain, then BRepCheck_Analyzer. Each input is assigned to the body that
/// contains one of its vertices. Throws GeometryError naming `what` and the failed step (fuse,
/// unify, validity check, an input not found in any body): never returns an unfused shape.
FuseResult fuse(const std::vector<Solid>& solids, const FuseOptions& options, const std::string& what);

/// How two solids meet.
struct SolidContact {
  double overlap_mm3 = 0;      ///< volume of a ∩ b (BRepAlgoAPI_Common)
  double shared_area_mm2 = 0;  ///< area of boundary faces the two have in common (touching faces)
  double distance_mm = 0;      ///< smallest distance between them (0 when they touch or overlap)
};
/// Overlap volume, touching area and distance of `a` and `b`, with the Boolean fuzzy value
/// `fuzzy_mm`. Throws GeometryError naming `what` when a Boolean step fails.
SolidContact contact(const Solid& a, const Solid& b, double fuzzy_mm, const std::string& what);

/// Removes OpenCASCADE's default console printer so that data-exchange statistics never reach
/// stdout (architecture.md, known quirks). Idempotent.
void silence_occt_messages();

}  // namespace umbrella::io
