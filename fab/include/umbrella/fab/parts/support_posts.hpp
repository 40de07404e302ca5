#pragma once
// Temporary supports of a deployment plan (issue 18) as parts: a post per held joint, standing on
// the floor and ending in a cup that the joint sits in, and a 1:1 floor template (DXF) that says
// where each post stands. The posts are removed once every spacer is in; they are printed (SLS) or
// cut from any stock: the STEP/STL solids and the heights in the bill of materials say what to make.
#include <string>
#include <vector>

#include "umbrella/io/dxf.hpp"
#include "umbrella/io/step_solid.hpp"

namespace umbrella::fab {

/// One post: where it holds its joint (mm, in the frame of the target state) and how high above
/// the floor (the plane through the target state's lowest joint) that is.
struct SupportPostSpec {
  int joint = -1;
  core::Vec3 position_mm = core::Vec3::Zero();
  double height_mm = 0;
};

struct SupportPostOptions {
  double width_mm = 30;      ///< across the flats of the hexagonal post (> 0)
  double cup_width_mm = 16;  ///< across the flats of the cup the joint sits in (< width_mm)
  double cup_depth_mm = 6;   ///< at most half the post's height on short posts
  double min_height_mm = 3;  ///< a joint lower than this gets a pad of this height
  void validate() const;     ///< throws InvalidInput naming the field
};

struct SupportPost {
  std::string name;  ///< "S1", "S2", ... in the plan's order
  int joint = -1;
  double height_mm = 0;  ///< overall, floor to the cup's rim
  double cup_depth_mm = 0;
  io::Solid solid;  ///< in the target state's frame, mm
};

/// The posts, one per spec, in order. Throws InvalidInput for a negative or non-finite height.
std::vector<SupportPost> build_support_posts(const std::vector<SupportPostSpec>& specs,
                                             const SupportPostOptions& options = {});

/// The floor template (units mm, R12): each post's footprint (layer SUPPORTS, closed hexagons) at
/// its floor position and its label with the height (layer LABELS), plus a 100 mm scale bar
/// (layer SCALE) to check the print's scale before placing the posts.
io::DxfDocument support_floor_template(const std::vector<SupportPost>& posts,
                                       const std::vector<SupportPostSpec>& specs,
                                       const SupportPostOptions& options = {});

}  // namespace umbrella::fab
