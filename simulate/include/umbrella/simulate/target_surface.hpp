#pragma once
// Closest points on the target surface S and on its boundary ∂S (paper §5.2.2). The AABB tree
// (CGAL) lives behind a pimpl so that CGAL headers stay out of this public header.
#include <memory>

#include "umbrella/core/geometry.hpp"

namespace umbrella::simulate {

struct ClosestPoint {
  core::Vec3 point = core::Vec3::Zero();
  /// Jacobian ∂P/∂Q of the projection: 0 for a face interior is I − nnᵀ, eeᵀ on an edge, 0 at
  /// a vertex (method-notes §2.6). Stored as the matrix itself.
  core::Mat3 jacobian = core::Mat3::Zero();
};

class TargetSurface {
 public:
  /// `mesh` in any consistent unit; queries use the same unit. Throws InvalidInput when empty.
  explicit TargetSurface(const core::TriangleMesh& mesh);
  ~TargetSurface();
  TargetSurface(TargetSurface&&) noexcept;
  TargetSurface& operator=(TargetSurface&&) noexcept;

  ClosestPoint closest(const core::Vec3& q) const { return closest(q, nullptr); }
  /// The same point, with `face_hint` (in/out) the face of a previous answer for a nearby query,
  /// or -1: the tree search starts from the distance to that face, which prunes most of the tree
  /// when the query moved little (Newton iterations and line-search trials). The answer does not
  /// depend on the hint (up to ties between equidistant faces).
  ClosestPoint closest(const core::Vec3& q, int* face_hint) const;
  /// Closest point on the boundary polyline (edges used by exactly one face).
  ClosestPoint closest_on_boundary(const core::Vec3& q) const;
  bool has_boundary() const;
  double bbox_diagonal() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace umbrella::simulate
