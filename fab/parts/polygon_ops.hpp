#pragma once
// Private to fab/ (parts/, cnc/, layout/): 2-D Boolean and offset operations on io::Region2 through Clipper
// (integer coordinates: 1 unit = 1 nm, so mm-scale parts keep sub-micrometre precision).
#include <vector>

#include "umbrella/io/step_solid.hpp"

namespace umbrella::fab::poly {

using io::Polygon2;
using io::Region2;

/// Axis-aligned rectangle [x0, x1] × [y0, y1], counter-clockwise.
Polygon2 rect(double x0, double y0, double x1, double y1);
/// Rectangle centred at c with half-sizes (hu, hv) along unit axes u and v (u ⟂ v), CCW.
Polygon2 oriented_rect(const core::Vec2& c, const core::Vec2& u, double hu, const core::Vec2& v, double hv);
/// Regular polygon with n sides and circumradius r centred at c, CCW.
Polygon2 regular_polygon(const core::Vec2& c, double r, int n, double phase = 0);
Polygon2 reversed(Polygon2 p);
/// `p` without repeated points (issue 19): a point within `tolerance` of the one kept before it is
/// dropped (the closing pair too), and so is a zero-width spike (a point whose neighbours
/// coincide). Then turned counter-clockwise when `ccw`, else clockwise.
Polygon2 cleaned(const Polygon2& p, double tolerance, bool ccw);

/// Union of (CCW) polygons; result regions have CCW outers and CW holes.
std::vector<Region2> unite(const std::vector<Polygon2>& polys);
/// subject − clips.
std::vector<Region2> subtract(const std::vector<Region2>& subject, const std::vector<Polygon2>& clips);
/// Offsets a region by delta (> 0 grows, < 0 shrinks) with round joins.
std::vector<Region2> offset(const Region2& r, double delta);
/// Area of the intersection of two regions, mm².
double intersection_area(const Region2& a, const Region2& b);
/// Smallest distance between the boundaries of two polygons (0 when they overlap).
double distance(const Polygon2& a, const Polygon2& b);
/// Distance from p to the boundary of polygon `poly`.
double distance_to_boundary(const core::Vec2& p, const Polygon2& poly);

}  // namespace umbrella::fab::poly
