#pragma once
// Checks a target surface before flattening (paper §5.1: the surface must flatten to one planar
// disk). Every problem raises GeometryError with a message naming it and the fix; consistent
// orientation and the side of the normal are repaired and reported instead.
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::design {

struct TargetCheckOptions {
  /// A face is degenerate when its area is below `degenerate_area_rel` × (bbox diagonal)².
  double degenerate_area_rel = 1e-12;
  /// When true (default), faces are flipped so that the area-weighted mean normal has z >= 0
  /// ("the surface bulges towards +z"); the report says so. When false, the orientation is only
  /// made consistent.
  bool orient_towards_plus_z = true;
  void validate() const;
};

struct TargetCheckReport {
  int vertices = 0, faces = 0;
  int unreferenced_vertices_removed = 0;
  int faces_reoriented = 0;        ///< faces flipped to make the orientation consistent
  bool flipped_to_plus_z = false;  ///< all faces flipped so the mean normal points to +z
  int boundary_vertices = 0;
  double area = 0;                 ///< mm²
  double bbox_diagonal = 0;        ///< mm
  std::vector<std::string> notes;  ///< human-readable repairs ("what we did")
};

/// Returns a cleaned copy of `mesh` (unused vertices dropped, faces consistently oriented with the
/// mean normal towards +z) after checking that it is a single topological disk. Throws
/// GeometryError naming the problem: non-finite or degenerate geometry, non-manifold edges or
/// vertices, non-orientable surface, several components, a closed surface (needs a cut), more
/// than one boundary loop (holes, with their sizes and centres), handles (genus > 0).
core::TriangleMesh prepare_target(const core::TriangleMesh& mesh, const TargetCheckOptions& options = {},
                                  TargetCheckReport* report = nullptr);

/// The boundary loop of a disk-like mesh (vertex indices in order, interior on the left when
/// the faces are counter-clockwise). Throws GeometryError if the mesh does not have exactly one.
std::vector<int> boundary_loop(const core::TriangleMesh& mesh);

}  // namespace umbrella::design
