#include "umbrella/spatial/triangle_tree.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

namespace umbrella::spatial {

namespace {
using K = CGAL::Simple_cartesian<double>;
using Point = K::Point_3;
using Triangle = K::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

Point to_point(const core::Vec3& v) {
  return {v.x(), v.y(), v.z()};
}
core::Vec3 to_vec(const Point& p) {
  return {p.x(), p.y(), p.z()};
}
}  // namespace

struct TriangleTree::Impl {
  std::vector<Triangle> triangles;
  Tree tree;
  Hit hit(const Tree::Point_and_primitive_id& r) const {
    return {to_vec(r.first), static_cast<int>(r.second - triangles.cbegin())};
  }
};

TriangleTree::TriangleTree() : impl_(std::make_unique<Impl>()) {}

TriangleTree::TriangleTree(const std::vector<core::Vec3>& V, const std::vector<std::array<int, 3>>& F)
    : impl_(std::make_unique<Impl>()) {
  impl_->triangles.reserve(F.size());
  for (const auto& f : F)
    impl_->triangles.emplace_back(to_point(V[f[0]]), to_point(V[f[1]]), to_point(V[f[2]]));
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
  impl_->tree.accelerate_distance_queries();
}

TriangleTree::~TriangleTree() = default;
TriangleTree::TriangleTree(TriangleTree&&) noexcept = default;
TriangleTree& TriangleTree::operator=(TriangleTree&&) noexcept = default;

TriangleTree::Hit TriangleTree::closest(const core::Vec3& q) const {
  return impl_->hit(impl_->tree.closest_point_and_primitive(to_point(q)));
}

TriangleTree::Hit TriangleTree::closest(const core::Vec3& q, int hint_face,
                                        const core::Vec3& hint_point) const {
  const Tree::Point_and_primitive_id hint(to_point(hint_point), impl_->triangles.cbegin() + hint_face);
  return impl_->hit(impl_->tree.closest_point_and_primitive(to_point(q), hint));
}

core::Vec3 TriangleTree::closest_on_face(int face, const core::Vec3& q) const {
  return to_vec(K().construct_projected_point_3_object()(impl_->triangles[face], to_point(q)));
}

int TriangleTree::faces() const {
  return static_cast<int>(impl_->triangles.size());
}

}  // namespace umbrella::spatial
