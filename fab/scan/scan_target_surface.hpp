#pragma once
// Private to fab/scan/: the target surface as a closest-point oracle with signed distances (the
// closest points come from spatial::TriangleTree, the project's one CGAL AABB tree).
#include <memory>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::fab::detail {

class TargetSurface {
 public:
  /// Throws InvalidInput for an empty mesh, bad indices, non-finite vertices or zero area.
  explicit TargetSurface(const core::TriangleMesh& mesh);
  ~TargetSurface();
  TargetSurface(const TargetSurface&) = delete;
  TargetSurface& operator=(const TargetSurface&) = delete;

  struct Hit {
    core::Vec3 point;        ///< closest point on the target
    core::Vec3 face_normal;  ///< unit normal of the closest triangle (for point-to-plane ICP)
    double signed_distance;  ///< |p − point|, signed by the angle-weighted pseudo-normal
    bool on_boundary;        ///< the closest point lies on a boundary edge or vertex
    int face;                ///< index of the closest triangle
  };
  /// `hint`: a previous hit for a nearby query (ICP iterations): bounds the tree search.
  Hit closest(const core::Vec3& p, const Hit* hint = nullptr) const;

  double diagonal() const { return diagonal_; }
  double area() const { return area_; }
  /// Area-uniform random points on the surface (fixed seed: reproducible).
  std::vector<core::Vec3> sample(int n, unsigned seed) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double diagonal_ = 0, area_ = 0;
};

}  // namespace umbrella::fab::detail
