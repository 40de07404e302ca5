#include "scan_target_surface.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_map>

#include "umbrella/core/error.hpp"
#include "umbrella/spatial/triangle_tree.hpp"

namespace umbrella::fab::detail {
namespace {
std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}
}  // namespace

struct TargetSurface::Impl {
  core::TriangleMesh mesh;
  std::vector<core::Vec3> face_normals;
  std::vector<core::Vec3> vertex_normals;               // angle-weighted pseudo-normals
  std::vector<std::array<core::Vec3, 3>> edge_normals;  // per face, edge k = (v_k, v_k+1)
  std::vector<std::array<bool, 3>> edge_on_boundary;    // per face: edge k has one face
  std::vector<bool> vertex_on_boundary;
  std::vector<double> cumulative_area;
  spatial::TriangleTree tree;
};

TargetSurface::TargetSurface(const core::TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  UMBRELLA_REQUIRE(!mesh.empty(), "target: the target mesh has no triangles");
  const int nv = static_cast<int>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    UMBRELLA_REQUIRE(mesh.vertices[i].allFinite(), "target: vertex ", i, " is not finite");
  Impl& m = *impl_;
  m.mesh = mesh;
  m.vertex_normals.assign(mesh.vertices.size(), core::Vec3::Zero());
  std::unordered_map<std::uint64_t, core::Vec3> edge_sum;
  std::unordered_map<std::uint64_t, int> edge_faces;
  edge_sum.reserve(mesh.faces.size() * 2);
  double area = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& F = mesh.faces[f];
    for (int v : F) UMBRELLA_REQUIRE(v >= 0 && v < nv, "target: face ", f, " refers to vertex ", v);
    const core::Vec3 &a = mesh.vertices[F[0]], &b = mesh.vertices[F[1]], &c = mesh.vertices[F[2]];
    const core::Vec3 cr = (b - a).cross(c - a);
    const double twice_area = cr.norm();
    const core::Vec3 n = twice_area > 0 ? core::Vec3(cr / twice_area) : core::Vec3::Zero();
    m.face_normals.push_back(n);
    area += 0.5 * twice_area;
    m.cumulative_area.push_back(area);
    // Angle-weighted vertex pseudo-normal (Bærentzen & Aanæs): Σ α_i n_i over incident faces.
    for (int k = 0; k < 3; ++k) {
      const core::Vec3& p = mesh.vertices[F[k]];
      const core::Vec3 e1 = mesh.vertices[F[(k + 1) % 3]] - p, e2 = mesh.vertices[F[(k + 2) % 3]] - p;
      const double d = e1.norm() * e2.norm();
      if (d > 0) m.vertex_normals[F[k]] += std::acos(std::clamp(e1.dot(e2) / d, -1.0, 1.0)) * n;
      // Edges: both faces weigh π. try_emplace with an explicit zero: operator[] would
      // default-construct the Eigen vector, which leaves it uninitialised (the sum then started
      // from leftover heap memory).
      edge_sum.try_emplace(edge_key(F[k], F[(k + 1) % 3]), core::Vec3::Zero()).first->second += n;
      ++edge_faces[edge_key(F[k], F[(k + 1) % 3])];
    }
  }
  UMBRELLA_REQUIRE(area > 0, "target: the target mesh has zero area");
  area_ = area;
  diagonal_ = core::bounding_box(mesh.vertices).diagonal();
  m.edge_normals.resize(mesh.faces.size());
  m.edge_on_boundary.resize(mesh.faces.size());
  m.vertex_on_boundary.assign(mesh.vertices.size(), false);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.faces[f][k], b = mesh.faces[f][(k + 1) % 3];
      m.edge_normals[f][k] = edge_sum.at(edge_key(a, b));
      m.edge_on_boundary[f][k] = edge_faces[edge_key(a, b)] == 1;
      if (m.edge_on_boundary[f][k]) m.vertex_on_boundary[a] = m.vertex_on_boundary[b] = true;
    }
  m.tree = spatial::TriangleTree(mesh.vertices, mesh.faces);
}

TargetSurface::~TargetSurface() = default;

TargetSurface::Hit TargetSurface::closest(const core::Vec3& p, const Hit* hint) const {
  const Impl& m = *impl_;
  const spatial::TriangleTree::Hit hit =
      hint ? m.tree.closest(p, hint->face, hint->point) : m.tree.closest(p);
  const auto f = static_cast<std::size_t>(hit.face);
  Hit h;
  h.point = hit.point;
  h.face_normal = m.face_normals[f];
  h.face = static_cast<int>(f);
  const core::Vec3 d = p - h.point;
  const double dist = d.norm();
  // Where on the triangle is the closest point? Barycentric coordinates decide whether the face
  // normal, an edge pseudo-normal or a vertex pseudo-normal gives the sign (an open target has no
  // inside, but near edges/vertices the face normal alone gives inconsistent signs).
  const auto& F = m.mesh.faces[f];
  const core::Vec3 &a = m.mesh.vertices[F[0]], &b = m.mesh.vertices[F[1]], &c = m.mesh.vertices[F[2]];
  const core::Vec3 v0 = b - a, v1 = c - a, v2 = h.point - a;
  const double d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1), d20 = v2.dot(v0), d21 = v2.dot(v1);
  const double den = d00 * d11 - d01 * d01;
  core::Vec3 pseudo = h.face_normal;
  h.on_boundary = false;
  if (den > 0) {
    const double w1 = (d11 * d20 - d01 * d21) / den, w2 = (d00 * d21 - d01 * d20) / den;
    const double bary[3] = {1 - w1 - w2, w1, w2};
    constexpr double kEps = 1e-7;
    int zeros = 0, nonzero_mask = 0;
    for (int k = 0; k < 3; ++k) {
      if (bary[k] <= kEps)
        ++zeros;
      else
        nonzero_mask |= 1 << k;
    }
    if (zeros == 2) {
      const int k = nonzero_mask == 1 ? 0 : nonzero_mask == 2 ? 1 : 2;
      pseudo = m.vertex_normals[F[k]];
      h.on_boundary = m.vertex_on_boundary[F[k]];
    } else if (zeros == 1) {
      // Edge between the two non-zero corners: edge k joins F[k] and F[k+1].
      const int k = nonzero_mask == 3 ? 0 : nonzero_mask == 6 ? 1 : 2;
      pseudo = m.edge_normals[f][k];
      h.on_boundary = m.edge_on_boundary[f][k];
    }
  }
  h.signed_distance = d.dot(pseudo) < 0 ? -dist : dist;
  return h;
}

std::vector<core::Vec3> TargetSurface::sample(int n, unsigned seed) const {
  const Impl& m = *impl_;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<core::Vec3> out;
  out.reserve(static_cast<std::size_t>(std::max(n, 0)));
  for (int i = 0; i < n; ++i) {
    const double r = U(rng) * area_;
    const auto it = std::lower_bound(m.cumulative_area.begin(), m.cumulative_area.end(), r);
    const auto f = static_cast<std::size_t>(std::min<std::ptrdiff_t>(
        it - m.cumulative_area.begin(), static_cast<std::ptrdiff_t>(m.mesh.faces.size()) - 1));
    double u = U(rng), v = U(rng);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    const auto& F = m.mesh.faces[f];
    const core::Vec3 &a = m.mesh.vertices[F[0]], &b = m.mesh.vertices[F[1]], &c = m.mesh.vertices[F[2]];
    out.push_back(a + u * (b - a) + v * (c - a));
  }
  return out;
}

}  // namespace umbrella::fab::detail
