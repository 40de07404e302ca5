#include "umbrella/simulate/target_surface.hpp"

#include <algorithm>
#include <utility>
#include <vector>

#include "umbrella/core/error.hpp"
#include "umbrella/spatial/triangle_tree.hpp"

namespace umbrella::simulate {
using core::Mat3;
using core::Vec3;

namespace {

// Closest point on segment [a, b] with the projection's Jacobian (eeᵀ inside, 0 at the ends).
ClosestPoint closest_on_segment(const Vec3& q, const Vec3& a, const Vec3& b) {
  const Vec3 e = b - a;
  const double len2 = e.squaredNorm();
  double s = len2 > 0 ? (q - a).dot(e) / len2 : 0.0;
  ClosestPoint c;
  if (s <= 0) {
    c.point = a;
  } else if (s >= 1) {
    c.point = b;
  } else {
    c.point = a + s * e;
    const Vec3 u = e / std::sqrt(len2);
    c.jacobian = u * u.transpose();
  }
  return c;
}
}  // namespace

struct TargetSurface::Impl {
  std::vector<Vec3> V;
  std::vector<std::array<int, 3>> F;
  spatial::TriangleTree tree;
  std::vector<std::array<int, 2>> boundary_edges;
  double diag = 0;
};

TargetSurface::TargetSurface(const core::TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  UMBRELLA_REQUIRE(!mesh.empty(), "the design has no target surface");
  impl_->V = mesh.vertices;
  impl_->F = mesh.faces;
  impl_->tree = spatial::TriangleTree(mesh.vertices, mesh.faces);
  // Boundary edges: those of one face only, in (min, max) order. Sorting the edge list is several
  // times faster than counting in a map on a 40k-face target (a deployment builds two surfaces).
  std::vector<std::pair<int, int>> edges;
  edges.reserve(3 * mesh.faces.size());
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i + 1;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) impl_->boundary_edges.push_back({edges[i].first, edges[i].second});
    i = j;
  }
  impl_->diag = core::bounding_box(mesh.vertices).diagonal();
}

TargetSurface::~TargetSurface() = default;
TargetSurface::TargetSurface(TargetSurface&&) noexcept = default;
TargetSurface& TargetSurface::operator=(TargetSurface&&) noexcept = default;

bool TargetSurface::has_boundary() const {
  return !impl_->boundary_edges.empty();
}
double TargetSurface::bbox_diagonal() const {
  return impl_->diag;
}

ClosestPoint TargetSurface::closest(const Vec3& q, int* face_hint) const {
  const spatial::TriangleTree& tree = impl_->tree;
  const spatial::TriangleTree::Hit res =
      face_hint && *face_hint >= 0 && *face_hint < tree.faces()
          ? tree.closest(q, *face_hint, tree.closest_on_face(*face_hint, q))
          : tree.closest(q);
  const int f = res.face;
  if (face_hint) *face_hint = f;
  const auto& tri = impl_->F[f];
  const Vec3 &a = impl_->V[tri[0]], &b = impl_->V[tri[1]], &c = impl_->V[tri[2]];
  ClosestPoint cp;
  cp.point = res.point;
  // Classify the closest feature from barycentric coordinates to get ∂P/∂Q.
  const Vec3 n = (b - a).cross(c - a);
  const double area2 = n.norm();
  if (area2 <= 0) return cp;
  const Vec3 p = cp.point;
  const double la = (b - p).cross(c - p).dot(n) / (area2 * area2);
  const double lb = (c - p).cross(a - p).dot(n) / (area2 * area2);
  const double lc = 1.0 - la - lb;
  const double eps = 1e-9;
  const int zeros = (la < eps) + (lb < eps) + (lc < eps);
  if (zeros == 0) {
    const Vec3 u = n / area2;
    cp.jacobian = Mat3::Identity() - u * u.transpose();
  } else if (zeros == 1) {
    const Vec3 e = la < eps ? (c - b) : (lb < eps ? (a - c) : (b - a));
    const Vec3 u = e.normalized();
    cp.jacobian = u * u.transpose();
  }
  return cp;
}

ClosestPoint TargetSurface::closest_on_boundary(const Vec3& q) const {
  UMBRELLA_REQUIRE(has_boundary(), "the target surface has no boundary to project boundary points onto");
  ClosestPoint best;
  double bd = 1e300;
  for (const auto& e : impl_->boundary_edges) {
    const ClosestPoint c = closest_on_segment(q, impl_->V[e[0]], impl_->V[e[1]]);
    const double d = (c.point - q).squaredNorm();
    if (d < bd) {
      bd = d;
      best = c;
    }
  }
  return best;
}

}  // namespace umbrella::simulate
