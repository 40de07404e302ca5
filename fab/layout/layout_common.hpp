#pragma once
// Private to fab/layout/: helpers shared by the CNC sheet nesting (layout.cpp) and the SLS build-volume
// arrangement (bed_layout.cpp): convex hulls, the inflated convex footprints fed to libnest2d, and
// the conversion to libnest2d items (integer nanometres).
#include <libnest2d/libnest2d.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "umbrella/io/step_solid.hpp"

// libnest2d's std::thread backend computes the no-fit polygons of a candidate against the items
// already placed with one std::async task per placed item, even with NfpPlacer's `parallel` off:
// thousands of short-lived threads per layout (most of the run time with a few hundred items,
// and it takes cores shared with other jobs). This explicit specialisation, visible before the
// first use in every translation unit that nests (they all include this header), runs that loop
// serially; the results are the same.
namespace libnest2d::__parallel {
template <>
inline void enumerate<libnest2d::_ItemGroup<libnest2d::PolygonImpl>::iterator>(
    libnest2d::_ItemGroup<libnest2d::PolygonImpl>::iterator from,
    libnest2d::_ItemGroup<libnest2d::PolygonImpl>::iterator to,
    std::function<void(libnest2d::_ItemRef<libnest2d::PolygonImpl>, size_t)> fn, std::launch /*policy*/) {
  for (size_t n = 0; from != to; ++from, ++n) fn(*from, n);
}
}  // namespace libnest2d::__parallel

namespace umbrella::fab::layout_detail {

constexpr double kNm = 1e6;  // libnest2d/Clipper units per mm
constexpr double kPi = 3.14159265358979323846;

inline double cross(const core::Vec2& o, const core::Vec2& a, const core::Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

/// Andrew's monotone chain; counter-clockwise, no repeated point, collinear points dropped.
inline io::Polygon2 convex_hull(std::vector<core::Vec2> pts) {
  std::sort(pts.begin(), pts.end(), [](const core::Vec2& a, const core::Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<core::Vec2> h(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  h.resize(k > 0 ? k - 1 : 0);
  return io::Polygon2{h};
}

/// Convex polygon containing hull(outline) ⊕ disk(radius): every vertex contributes the vertices
/// of a circumscribed `dirs`-gon (radius / cos(π/dirs)), so the result over-covers the round
/// offset by at most 1/cos(π/dirs) − 1 of the radius (2 % for 16, 8 % for 8). Few vertices keep
/// libnest2d's no-fit polygons cheap (a Clipper round offset at µm tolerance has hundreds per
/// corner).
inline io::Polygon2 inflated_hull(const std::vector<core::Vec2>& points, double radius, int dirs = 16) {
  const int kDirs = dirs;
  const double R = radius / std::cos(kPi / kDirs);
  std::vector<core::Vec2> pts;
  const io::Polygon2 h = convex_hull(points);
  for (const auto& q : h.points)
    for (int k = 0; k < kDirs; ++k) {
      const double a = 2 * kPi * k / kDirs;
      pts.push_back(q + R * core::Vec2(std::cos(a), std::sin(a)));
    }
  return convex_hull(pts);
}

/// libnest2d wants clockwise, explicitly closed contours (its Clipper backend convention).
inline libnest2d::Item to_item(const io::Polygon2& ccw) {
  ClipperLib::Path path;
  for (auto it = ccw.points.rbegin(); it != ccw.points.rend(); ++it)
    path.emplace_back(static_cast<ClipperLib::cInt>(std::llround(it->x() * kNm)),
                      static_cast<ClipperLib::cInt>(std::llround(it->y() * kNm)));
  path.push_back(path.front());
  return libnest2d::Item(path);
}

/// Replaces libnest2d's default placement objective (distance of the candidate's box centre to the
/// bin centre, then the pile is shifted to the aligned corner) by the area of the box around the
/// pile and the candidate, plus a small pull towards the bin's lower-left corner. The default
/// spreads the parts in a round pile around the sheet centre; this one keeps the pile a compact
/// rectangle (on the bundled dome, 1000 x 600 sheets: footprint boxes 3x smaller, see the README),
/// which leaves one large offcut and fills small sheets better. Positions that leave the bin
/// score above any inside one, like the default's overfit term.
inline void use_compact_objective(
    libnest2d::NestConfig<libnest2d::NfpPlacer, libnest2d::FirstFitSelection>& cfg,
    const libnest2d::Box& bin) {
  struct State {
    bool has_pile = false;
    libnest2d::Box pile;
  };
  auto state = std::make_shared<State>();
  cfg.placer_config.before_packing = [state](const libnest2d::nfp::Shapes<libnest2d::PolygonImpl>& merged,
                                             const libnest2d::_ItemGroup<libnest2d::PolygonImpl>&,
                                             const libnest2d::_ItemGroup<libnest2d::PolygonImpl>&) {
    state->has_pile = !merged.empty();
    if (state->has_pile) state->pile = libnest2d::sl::boundingBox(merged);
  };
  const double x0 = static_cast<double>(bin.minCorner().X), y0 = static_cast<double>(bin.minCorner().Y);
  const double w = static_cast<double>(bin.width()), h = static_cast<double>(bin.height());
  cfg.placer_config.object_function = [state, x0, y0, w, h](const libnest2d::Item& item) {
    const libnest2d::Box b = item.boundingBox();
    const double bx0 = static_cast<double>(b.minCorner().X), by0 = static_cast<double>(b.minCorner().Y);
    const double bx1 = static_cast<double>(b.maxCorner().X), by1 = static_cast<double>(b.maxCorner().Y);
    double fx0 = bx0, fy0 = by0, fx1 = bx1, fy1 = by1;
    if (state->has_pile) {
      fx0 = std::min(fx0, static_cast<double>(state->pile.minCorner().X));
      fy0 = std::min(fy0, static_cast<double>(state->pile.minCorner().Y));
      fx1 = std::max(fx1, static_cast<double>(state->pile.maxCorner().X));
      fy1 = std::max(fy1, static_cast<double>(state->pile.maxCorner().Y));
    }
    const double over = std::max(0.0, bx1 - (x0 + w)) + std::max(0.0, by1 - (y0 + h)) +
                        std::max(0.0, x0 - bx0) + std::max(0.0, y0 - by0);
    const double outside = over > 0 ? 10.0 + over / (w + h) : 0.0;
    return outside + (fx1 - fx0) * (fy1 - fy0) / (w * h) + 0.01 * ((bx1 - x0) / w + (by1 - y0) / h);
  };
}

/// Rotation of a 2-D point by `deg` degrees about the origin.
inline core::Vec2 rotated(const core::Vec2& q, double deg) {
  const double a = deg * kPi / 180.0, c = std::cos(a), s = std::sin(a);
  return core::Vec2(c * q.x() - s * q.y(), s * q.x() + c * q.y());
}

/// Width and height of the axis-aligned box of `poly` rotated by `deg`.
inline core::Vec2 rotated_extent(const io::Polygon2& poly, double deg) {
  core::Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto& q : poly.points) {
    const core::Vec2 t = rotated(q, deg);
    lo = lo.cwiseMin(t);
    hi = hi.cwiseMax(t);
  }
  return hi - lo;
}

inline std::string fmt_num(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

inline std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '&')
      o += "&amp;";
    else if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

}  // namespace umbrella::fab::layout_detail
