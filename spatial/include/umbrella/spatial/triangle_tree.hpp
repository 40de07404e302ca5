#pragma once
// Closest points on a triangle mesh: a CGAL AABB tree (AABB_tree over Triangle_3 primitives with
// accelerated distance queries) behind a pimpl, so that CGAL stays inside triangle_tree.cpp. Built
// once; const queries may run from several threads.
#include <array>
#include <memory>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::spatial {

class TriangleTree {
 public:
  TriangleTree();  ///< empty: no query allowed until a built tree is assigned
  /// Indices must be valid (the caller checks them); degenerate triangles are allowed.
  TriangleTree(const std::vector<core::Vec3>& vertices, const std::vector<std::array<int, 3>>& faces);
  ~TriangleTree();
  TriangleTree(TriangleTree&&) noexcept;
  TriangleTree& operator=(TriangleTree&&) noexcept;

  struct Hit {
    core::Vec3 point = core::Vec3::Zero();  ///< closest point on the mesh
    int face = -1;                          ///< its triangle (index into `faces`)
  };
  Hit closest(const core::Vec3& q) const;
  /// The same query, with the search bounded by a known point `hint_point` on face `hint_face`
  /// (a previous answer for a nearby query): most of the tree is pruned when the query moved little.
  /// The answer does not depend on the hint up to ties between equidistant faces.
  Hit closest(const core::Vec3& q, int hint_face, const core::Vec3& hint_point) const;
  /// The point of triangle `face` closest to q (a hint for closest()).
  core::Vec3 closest_on_face(int face, const core::Vec3& q) const;
  int faces() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace umbrella::spatial
