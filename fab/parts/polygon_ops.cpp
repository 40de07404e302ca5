#include "polygon_ops.hpp"

#include <clipper.hpp>
#include <cmath>

#include "umbrella/core/error.hpp"

namespace umbrella::fab::poly {

namespace {
constexpr double kScale = 1e6;  // Clipper units per mm
// Round joins: max deviation of the arc chords from the true arc, in Clipper units (0.5 µm).
constexpr double kArcTolerance = 0.5e-3 * kScale;

ClipperLib::Path to_path(const Polygon2& p) {
  ClipperLib::Path out;
  out.reserve(p.points.size());
  for (const auto& q : p.points)
    out.emplace_back(static_cast<ClipperLib::cInt>(std::llround(q.x() * kScale)),
                     static_cast<ClipperLib::cInt>(std::llround(q.y() * kScale)));
  return out;
}
Polygon2 to_polygon(const ClipperLib::Path& p) {
  Polygon2 out;
  out.points.reserve(p.size());
  for (const auto& q : p) out.points.emplace_back(q.X / kScale, q.Y / kScale);
  return out;
}
ClipperLib::Paths to_paths(const Region2& r) {
  ClipperLib::Paths out{to_path(r.outer)};
  for (const auto& h : r.holes) out.push_back(to_path(h));
  return out;
}

void collect(const ClipperLib::PolyNode* node, std::vector<Region2>& out) {
  for (const ClipperLib::PolyNode* child : node->Childs) {
    // child is an outer contour; its children are holes, whose children are islands again.
    Region2 r;
    r.outer = to_polygon(child->Contour);
    if (io::signed_area(r.outer) < 0) r.outer = reversed(r.outer);
    for (const ClipperLib::PolyNode* hole : child->Childs) {
      Polygon2 h = to_polygon(hole->Contour);
      if (io::signed_area(h) > 0) h = reversed(h);
      r.holes.push_back(std::move(h));
      collect(hole, out);
    }
    out.push_back(std::move(r));
  }
}

std::vector<Region2> run(ClipperLib::Clipper& c, ClipperLib::ClipType type) {
  ClipperLib::PolyTree tree;
  UMBRELLA_REQUIRE_AS(GeometryError, c.Execute(type, tree, ClipperLib::pftNonZero, ClipperLib::pftNonZero),
                      "polygon Boolean operation failed");
  std::vector<Region2> out;
  collect(&tree, out);
  return out;
}

double seg_point_distance(const core::Vec2& p, const core::Vec2& a, const core::Vec2& b) {
  const core::Vec2 ab = b - a;
  const double L2 = ab.squaredNorm();
  const double t = L2 > 0 ? std::clamp((p - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}
}  // namespace

Polygon2 rect(double x0, double y0, double x1, double y1) {
  return Polygon2{{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
}

Polygon2 oriented_rect(const core::Vec2& c, const core::Vec2& u, double hu, const core::Vec2& v, double hv) {
  Polygon2 p{{c - hu * u - hv * v, c + hu * u - hv * v, c + hu * u + hv * v, c - hu * u + hv * v}};
  if (io::signed_area(p) < 0) p = reversed(p);
  return p;
}

Polygon2 regular_polygon(const core::Vec2& c, double r, int n, double phase) {
  Polygon2 p;
  for (int i = 0; i < n; ++i) {
    const double a = phase + 2 * M_PI * i / n;
    p.points.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a));
  }
  return p;
}

Polygon2 cleaned(const Polygon2& p, double tolerance, bool ccw) {
  std::vector<core::Vec2> out;
  for (const core::Vec2& q : p.points)
    if (out.empty() || (q - out.back()).norm() > tolerance) out.push_back(q);
  while (out.size() > 1 && (out.front() - out.back()).norm() <= tolerance) out.pop_back();
  for (bool changed = true; changed && out.size() > 3;) {
    changed = false;
    for (std::size_t i = 0; i < out.size() && out.size() > 3; ++i) {
      const std::size_t n = out.size(), prev = (i + n - 1) % n, next = (i + 1) % n;
      if ((out[prev] - out[next]).norm() > tolerance) continue;
      // prev → i → next comes back where it started: drop the excursion and the duplicate.
      const std::size_t hi = std::max(i, next), lo = std::min(i, next);
      out.erase(out.begin() + static_cast<std::ptrdiff_t>(hi));
      out.erase(out.begin() + static_cast<std::ptrdiff_t>(lo));
      changed = true;
    }
  }
  Polygon2 r{out};
  if ((io::signed_area(r) > 0) != ccw) r = reversed(std::move(r));
  return r;
}

Polygon2 reversed(Polygon2 p) {
  std::reverse(p.points.begin(), p.points.end());
  return p;
}

std::vector<Region2> unite(const std::vector<Polygon2>& polys) {
  ClipperLib::Clipper c;
  for (const auto& p : polys) c.AddPath(to_path(p), ClipperLib::ptSubject, true);
  return run(c, ClipperLib::ctUnion);
}

std::vector<Region2> subtract(const std::vector<Region2>& subject, const std::vector<Polygon2>& clips) {
  ClipperLib::Clipper c;
  for (const auto& r : subject) c.AddPaths(to_paths(r), ClipperLib::ptSubject, true);
  for (const auto& p : clips) {
    Polygon2 q = p;
    if (io::signed_area(q) < 0) q = reversed(q);
    c.AddPath(to_path(q), ClipperLib::ptClip, true);
  }
  return run(c, ClipperLib::ctDifference);
}

std::vector<Region2> offset(const Region2& r, double delta) {
  ClipperLib::ClipperOffset co(2.0, kArcTolerance);
  co.AddPaths(to_paths(r), ClipperLib::jtRound, ClipperLib::etClosedPolygon);
  ClipperLib::PolyTree tree;
  co.Execute(tree, delta * kScale);
  std::vector<Region2> out;
  collect(&tree, out);
  return out;
}

double intersection_area(const Region2& a, const Region2& b) {
  ClipperLib::Clipper c;
  c.AddPaths(to_paths(a), ClipperLib::ptSubject, true);
  c.AddPaths(to_paths(b), ClipperLib::ptClip, true);
  double s = 0;
  for (const auto& r : run(c, ClipperLib::ctIntersection)) s += io::area(r);
  return s;
}

double distance_to_boundary(const core::Vec2& p, const Polygon2& poly) {
  double d = 1e300;
  const std::size_t n = poly.points.size();
  for (std::size_t i = 0; i < n; ++i)
    d = std::min(d, seg_point_distance(p, poly.points[i], poly.points[(i + 1) % n]));
  return d;
}

double distance(const Polygon2& a, const Polygon2& b) {
  Region2 ra{a, {}}, rb{b, {}};
  if (io::signed_area(ra.outer) < 0) ra.outer = reversed(ra.outer);
  if (io::signed_area(rb.outer) < 0) rb.outer = reversed(rb.outer);
  if (intersection_area(ra, rb) > 1e-9) return 0.0;
  double d = 1e300;
  for (const auto& p : a.points) d = std::min(d, distance_to_boundary(p, b));
  for (const auto& p : b.points) d = std::min(d, distance_to_boundary(p, a));
  return d;
}

}  // namespace umbrella::fab::poly
