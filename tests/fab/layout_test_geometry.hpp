#pragma once
// Independent 2-D geometry for the layout tests (no Clipper, no library code): segment distances,
// point-in-polygon, polygon distance, boxes and convex hulls.
#include <algorithm>
#include <vector>

#include "umbrella/io/step_solid.hpp"

namespace umbrella::test {

using core::Vec2;

inline double segment_distance_point(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
  return (a + t * ab - p).norm();
}
inline bool segments_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  auto orient = [](const Vec2& p, const Vec2& q, const Vec2& r) {
    return (q.x() - p.x()) * (r.y() - p.y()) - (q.y() - p.y()) * (r.x() - p.x());
  };
  const double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  return ((o1 > 0) != (o2 > 0)) && ((o3 > 0) != (o4 > 0));
}
inline double segment_distance(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  if (segments_cross(a, b, c, d)) return 0;
  return std::min({segment_distance_point(a, c, d), segment_distance_point(b, c, d),
                   segment_distance_point(c, a, b), segment_distance_point(d, a, b)});
}
inline bool inside(const Vec2& p, const io::Polygon2& poly) {
  bool in = false;
  const auto& P = poly.points;
  for (std::size_t i = 0, j = P.size() - 1; i < P.size(); j = i++)
    if ((P[i].y() > p.y()) != (P[j].y() > p.y()) &&
        p.x() < (P[j].x() - P[i].x()) * (p.y() - P[i].y()) / (P[j].y() - P[i].y()) + P[i].x())
      in = !in;
  return in;
}
// Distance between two simple polygons' regions (0 when they overlap or nest).
inline double polygon_distance(const io::Polygon2& A, const io::Polygon2& B) {
  if (inside(A.points.front(), B) || inside(B.points.front(), A)) return 0;
  double d = 1e300;
  const std::size_t n = A.points.size(), m = B.points.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < m; ++j)
      d = std::min(d,
                   segment_distance(A.points[i], A.points[(i + 1) % n], B.points[j], B.points[(j + 1) % m]));
  return d;
}
struct Box2 {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
};
inline Box2 box_of(const io::Polygon2& p) {
  Box2 b;
  for (const auto& q : p.points) {
    b.x0 = std::min(b.x0, q.x());
    b.y0 = std::min(b.y0, q.y());
    b.x1 = std::max(b.x1, q.x());
    b.y1 = std::max(b.y1, q.y());
  }
  return b;
}

// Convex hull (Andrew's monotone chain), counter-clockwise, collinear points dropped.
inline io::Polygon2 convex_hull(std::vector<Vec2> pts) {
  std::sort(pts.begin(), pts.end(),
            [](const Vec2& a, const Vec2& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
  auto cross = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Vec2> h(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {  // lower chain
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {  // upper chain
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  h.resize(k > 1 ? k - 1 : k);
  io::Polygon2 out;
  out.points = std::move(h);
  return out;
}

}  // namespace umbrella::test
