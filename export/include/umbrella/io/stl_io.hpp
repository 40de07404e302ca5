#pragma once
// Triangulation of solids (BRepMesh_IncrementalMesh), closed-mesh checks and binary STL I/O.
// STL has no unit field: we write "units=mm" into the 80-byte header.
#include <string>

#include "umbrella/core/geometry.hpp"
#include "umbrella/io/step_solid.hpp"

namespace umbrella::io {

struct MeshOptions {
  double linear_deflection_mm = 0.05;    ///< max chord distance to the surface, mm (> 0)
  double angular_deflection_rad = 0.35;  ///< max angle between adjacent facets, rad (> 0)
  void validate() const;                 ///< throws InvalidInput naming the field
};

/// Meshes a solid; vertices shared by adjacent faces are merged, triangles are oriented with the
/// face orientation (outward normals). Throws GeometryError naming `what` when meshing fails.
core::TriangleMesh triangulate(const Solid& solid, const MeshOptions& options, const std::string& what);

struct MeshCheck {
  int triangles = 0;
  int boundary_edges = 0;      ///< undirected edges used by one triangle
  int non_manifold_edges = 0;  ///< undirected edges used by more than two triangles
  int misoriented_edges = 0;   ///< edges whose two triangles traverse it in the same direction
  int degenerate_triangles = 0;
  double volume_mm3 = 0;  ///< signed volume (divergence theorem); > 0 for outward normals
  bool watertight() const { return boundary_edges == 0 && non_manifold_edges == 0; }
  bool consistently_oriented() const { return misoriented_edges == 0; }
  bool ok() const { return triangles > 0 && watertight() && consistently_oriented() && volume_mm3 > 0; }
};
/// Each undirected edge must be used by exactly two triangles, in opposite directions.
MeshCheck check_mesh(const core::TriangleMesh& mesh);

/// Appends `b` to `a` (vertex indices shifted).
void append_mesh(core::TriangleMesh& a, const core::TriangleMesh& b);

/// Binary STL, atomically; header states "units=mm" and `name`. Throws IoError.
void write_stl_binary(const std::string& path, const core::TriangleMesh& mesh, const std::string& name);
/// Reads binary STL; vertices with bit-identical float coordinates are merged. Throws IoError.
core::TriangleMesh read_stl_binary(const std::string& path, std::string* header = nullptr);

}  // namespace umbrella::io
