#include "umbrella/fab/parts/part_label.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <vector>

#include <spdlog/spdlog.h>

#include "polygon_ops.hpp"
#include "umbrella/fab/parts/parts.hpp"

namespace umbrella::fab {

using core::Vec2;

namespace {

constexpr double kPi = 3.14159265358979323846;

// The free region as a flat list of closed rings (outers CCW, holes CW), enough for the two
// queries below: inside (even-odd over all rings) and distance to the boundary.
struct FreeRegion {
  std::vector<std::vector<Vec2>> rings;
  core::BoundingBox box;
};

bool inside(const FreeRegion& f, const Vec2& p) {
  bool in = false;
  for (const auto& ring : f.rings)
    for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
      const Vec2 &a = ring[i], &b = ring[j];
      if ((a.y() > p.y()) != (b.y() > p.y()) &&
          p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
        in = !in;
    }
  return in;
}

double segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 e = b - a;
  const double l2 = e.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(e) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * e)).norm();
}

double boundary_distance(const FreeRegion& f, const Vec2& p) {
  double d = 1e300;
  for (const auto& ring : f.rings)
    for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++)
      d = std::min(d, segment_distance(p, ring[j], ring[i]));
  return d;
}

double cross(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Closed segments [a, b] and [c, d] touch or cross.
bool segments_meet(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  auto on = [](const Vec2& p, const Vec2& q, const Vec2& r, double c) {  // r on [p, q] when collinear
    return c == 0 && std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) &&
           std::min(p.y(), q.y()) <= r.y() && r.y() <= std::max(p.y(), q.y());
  };
  return on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4);
}

bool inside_box(const std::array<Vec2, 4>& q, const Vec2& p) {
  for (int k = 0; k < 4; ++k)
    if (cross(q[(k + 1) % 4] - q[k], p - q[k]) < 0) return false;
  return true;
}

// The box lies in F: its corners are inside, no boundary edge of F meets its edges, and no ring
// of F (a hole) lies wholly inside it.
bool box_fits(const FreeRegion& f, const std::array<Vec2, 4>& q) {
  for (const Vec2& c : q)
    if (!inside(f, c)) return false;
  for (const auto& ring : f.rings) {
    if (inside_box(q, ring.front())) return false;
    for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++)
      for (int k = 0; k < 4; ++k)
        if (segments_meet(ring[j], ring[i], q[k], q[(k + 1) % 4])) return false;
  }
  return true;
}

FreeRegion free_region(const Part& part, double clearance) {
  std::vector<io::Polygon2> blocked;
  for (const auto& pk : part.pockets)
    for (const auto& r : poly::offset(pk.machining_region, clearance)) blocked.push_back(r.outer);
  // Shrinking the outline region grows its holes by the clearance too. A part narrower than twice
  // the clearance leaves nothing (Clipper refuses an empty subject).
  const std::vector<io::Region2> shrunk = poly::offset(part.outline, -clearance);
  FreeRegion f;
  if (shrunk.empty()) return f;
  const std::vector<io::Region2> free = blocked.empty() ? shrunk : poly::subtract(shrunk, blocked);
  for (const auto& r : free) {
    f.rings.push_back(r.outer.points);
    for (const auto& h : r.holes) f.rings.push_back(h.points);
  }
  f.rings.erase(std::remove_if(f.rings.begin(), f.rings.end(), [](const auto& r) { return r.size() < 3; }),
                f.rings.end());
  for (const auto& ring : f.rings)
    for (const Vec2& p : ring) f.box.extend({p.x(), p.y(), 0});
  return f;
}

// Reading directions to try: along x and y, and along the two longest outline edges (arm pairs
// carry their label along a beam), each in the half-plane that reads left to right.
std::vector<Vec2> candidate_directions(const Part& part) {
  std::vector<std::pair<double, Vec2>> edges;
  const auto& pts = part.outline.outer.points;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Vec2 e = pts[(i + 1) % pts.size()] - pts[i];
    if (e.norm() > 0) edges.emplace_back(e.norm(), e.normalized());
  }
  std::stable_sort(edges.begin(), edges.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<Vec2> dirs{Vec2::UnitX(), Vec2::UnitY()};
  for (const auto& [len, e] : edges) {
    if (dirs.size() == 4) break;
    const Vec2 u = e.x() < 0 || (e.x() == 0 && e.y() < 0) ? Vec2(-e) : e;
    bool known = false;
    for (const Vec2& d : dirs) known |= std::abs(cross(d, u)) < std::sin(5 * kPi / 180);
    if (!known) dirs.push_back(u);
  }
  return dirs;
}

PartLabel label_at(const std::string& text, double height, const Vec2& centre, const Vec2& dir) {
  PartLabel l;
  l.text = text;
  l.height_mm = height;
  l.centre = centre;
  l.direction = dir;
  return l;
}

}  // namespace

double PartLabel::angle_deg() const {
  return std::atan2(direction.y(), direction.x()) * 180 / kPi;
}

Vec2 PartLabel::insertion() const {
  const Vec2 n(-direction.y(), direction.x());
  // Box from kLabelDescent·h below the baseline to h above it, centred on `centre`.
  return centre - 0.5 * width_mm() * direction + (kLabelDescent - 0.5 * (1 + kLabelDescent)) * height_mm * n;
}

std::array<Vec2, 4> PartLabel::box() const {
  const Vec2 n(-direction.y(), direction.x());
  const Vec2 u = 0.5 * width_mm() * direction, v = 0.5 * box_height_mm() * n;
  return {centre - u - v, centre + u - v, centre + u + v, centre - u + v};
}

std::string abbreviated_label(const std::string& name) {
  const auto slash = name.find('/');
  if (slash == std::string::npos) return name;
  std::string out = name.substr(0, slash);
  const std::string rest = name.substr(slash + 1);
  const std::string plate = "plate-";
  if (rest.compare(0, plate.size(), plate) == 0 && rest.size() > plate.size())
    out += static_cast<char>(std::toupper(static_cast<unsigned char>(rest[plate.size()])));
  return out;
}

PartLabel place_label(const Part& part, double clearance) {
  const FreeRegion f = free_region(part, clearance);
  if (f.rings.empty()) return {};
  const std::vector<Vec2> dirs = candidate_directions(part);
  // Grid of candidate centres, each with its depth inside F (distance to F's boundary).
  const double w = f.box.hi.x() - f.box.lo.x(), h = f.box.hi.y() - f.box.lo.y();
  const double step = std::clamp(std::min(w, h) / 40, 0.25, 1.0);
  std::vector<std::pair<double, Vec2>> centres;
  for (double y = f.box.lo.y() + 0.5 * step; y < f.box.hi.y(); y += step)
    for (double x = f.box.lo.x() + 0.5 * step; x < f.box.hi.x(); x += step) {
      const Vec2 c(x, y);
      if (inside(f, c)) centres.emplace_back(boundary_distance(f, c), c);
    }
  std::stable_sort(centres.begin(), centres.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  const std::string full = part.name, shortened = abbreviated_label(part.name);
  std::vector<std::pair<std::string, double>> texts;
  for (double height : {1.5, 1.2, 1.0}) texts.emplace_back(full, height);
  if (shortened != full)
    for (double height : {1.5, 1.2, 1.0}) texts.emplace_back(shortened, height);
  for (const auto& [text, height] : texts) {
    // The box contains the disc of radius box_height / 2 about its centre: shallower centres fail.
    const double need = 0.5 * (1 + kLabelDescent) * height;
    for (const auto& [depth, c] : centres) {
      if (depth < need) break;
      for (const Vec2& d : dirs) {
        const PartLabel l = label_at(text, height, c, d);
        if (box_fits(f, l.box())) return l;
      }
    }
  }
  return {};
}

PartLabel placed_label(const PartLabel& local, bool mirrored, double rotation_deg, const Vec2& offset) {
  PartLabel l = local;
  const double a = rotation_deg * kPi / 180, ca = std::cos(a), sa = std::sin(a);
  auto turn = [&](const Vec2& p) {
    const Vec2 m(mirrored ? -p.x() : p.x(), p.y());
    return Vec2(ca * m.x() - sa * m.y(), sa * m.x() + ca * m.y());
  };
  l.centre = turn(local.centre) + offset;
  l.direction = turn(local.direction);
  // Read left to right (or bottom to top): a flipped direction covers the same box.
  if (l.direction.x() < -1e-12 || (std::abs(l.direction.x()) <= 1e-12 && l.direction.y() < 0))
    l.direction = -l.direction;
  return l;
}

void label_parts(PartSet& set, double clearance_mm) {
  for (Part& p : set.parts) {
    if (p.kind == PartKind::Spacer) continue;  // printed, not milled
    // 1 µm more than asked: the polygon offsets work on a 1 nm grid, and the clearance is a minimum.
    p.label = place_label(p, clearance_mm + 1e-3);
    if (!p.label.placed())
      spdlog::warn("{}: no room for its engraved label ({} mm clear of edges, holes and pockets): left out",
                   p.name, clearance_mm);
  }
}

}  // namespace umbrella::fab
