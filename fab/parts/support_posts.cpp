// Support posts of a deployment plan (see support_posts.hpp).
#include "umbrella/fab/parts/support_posts.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "polygon_ops.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::fab {
namespace {

io::Region2 hexagon(double across_flats) {
  return io::Region2{poly::regular_polygon(core::Vec2::Zero(), across_flats / std::sqrt(3.0), 6), {}};
}

// The floor lies height_mm below the held joint.
io::Placement floor_placement(const SupportPostSpec& s) {
  io::Placement p;
  p.origin = s.position_mm - core::Vec3(0, 0, s.height_mm);
  return p;
}

}  // namespace

void SupportPostOptions::validate() const {
  UMBRELLA_REQUIRE(std::isfinite(width_mm) && width_mm > 0, "support posts: width_mm must be > 0");
  UMBRELLA_REQUIRE(std::isfinite(cup_width_mm) && cup_width_mm > 0 && cup_width_mm < width_mm,
                   "support posts: cup_width_mm must lie in (0, width_mm)");
  UMBRELLA_REQUIRE(std::isfinite(cup_depth_mm) && cup_depth_mm >= 0,
                   "support posts: cup_depth_mm must be >= 0");
  UMBRELLA_REQUIRE(std::isfinite(min_height_mm) && min_height_mm > 0,
                   "support posts: min_height_mm must be > 0");
}

std::vector<SupportPost> build_support_posts(const std::vector<SupportPostSpec>& specs,
                                             const SupportPostOptions& o) {
  o.validate();
  std::vector<SupportPost> out;
  for (std::size_t k = 0; k < specs.size(); ++k) {
    const SupportPostSpec& s = specs[k];
    SupportPost post;
    post.name = "S" + std::to_string(k + 1);
    post.joint = s.joint;
    UMBRELLA_REQUIRE(std::isfinite(s.height_mm) && s.height_mm >= 0 && s.position_mm.allFinite(), post.name,
                     ": the joint's height above the floor must be finite and >= 0, got ", s.height_mm,
                     " mm");
    // The joint sits in the cup: the rim reaches the joint's height, the cup's floor lies
    // cup_depth below it (half the post on short ones, so that a pad keeps a solid bottom).
    post.height_mm = std::max(s.height_mm, o.min_height_mm);
    post.cup_depth_mm = std::min(o.cup_depth_mm, 0.5 * post.height_mm);
    SupportPostSpec floor_at = s;
    floor_at.height_mm = post.height_mm;
    const io::Placement at = floor_placement(floor_at);
    io::Solid body = io::extrude(hexagon(o.width_mm), at, 0, post.height_mm, post.name);
    if (post.cup_depth_mm > 0)
      body = io::subtract(body,
                          {io::extrude(hexagon(o.cup_width_mm), at, post.height_mm - post.cup_depth_mm,
                                       post.height_mm + 1, post.name + "/cup")},
                          post.name);
    post.solid = body;
    out.push_back(std::move(post));
  }
  return out;
}

io::DxfDocument support_floor_template(const std::vector<SupportPost>& posts,
                                       const std::vector<SupportPostSpec>& specs,
                                       const SupportPostOptions& o) {
  UMBRELLA_REQUIRE(posts.size() == specs.size(), "support floor template: ", posts.size(), " posts for ",
                   specs.size(), " specs");
  io::DxfDocument doc;
  doc.layers = {{"SUPPORTS", 1}, {"LABELS", 3}, {"SCALE", 5}};
  double x_min = std::numeric_limits<double>::infinity(), y_min = x_min;
  for (std::size_t k = 0; k < posts.size(); ++k) {
    const core::Vec2 c(specs[k].position_mm.x(), specs[k].position_mm.y());
    io::DxfPolyline footprint{"SUPPORTS", {}, 0, true};
    for (const auto& p : hexagon(o.width_mm).outer.points) footprint.points.push_back(c + p);
    doc.polylines.push_back(std::move(footprint));
    char label[96];
    std::snprintf(label, sizeof label, "%s joint %d h=%.1f mm", posts[k].name.c_str(), posts[k].joint,
                  posts[k].height_mm);
    doc.texts.push_back({"LABELS", c + core::Vec2(0.6 * o.width_mm, -2.5), 5.0, label, 0});
    x_min = std::min(x_min, c.x() - o.width_mm);
    y_min = std::min(y_min, c.y() - o.width_mm);
  }
  if (!posts.empty()) {
    const core::Vec2 a(x_min, y_min - 20);
    doc.polylines.push_back({"SCALE", {a, a + core::Vec2(100, 0)}, 0, false});
    doc.texts.push_back({"SCALE", a + core::Vec2(0, -8), 5.0, "100 mm", 0});
  }
  return doc;
}

}  // namespace umbrella::fab
