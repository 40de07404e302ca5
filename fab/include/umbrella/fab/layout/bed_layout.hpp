#pragma once
// SLS build-volume layouts (issue #7): N copies of the one-piece umbrella mesh plus the loose
// parts (spacers) arranged inside a powder bed, then re-checked by an independent validator.
//
// Bodies. A *body* is one printed object: the `piece` (every non-spacer part of the design fused
// into the one-piece print of its compact rest state, the object `export --stl` writes) or a loose
// part (`U012/spacer`). Each copy c = 1..N of the design contributes one of every body.
//
// Geometry (all mm; bed coordinates: x, y on the bed floor, z up, origin at a floor corner).
// A placement maps rest-state coordinates to the bed: bed = M · rest + translation with
// M = Rz(rotation_deg) · O, O the placement's orientation: `as-built` (identity; the piece always
// prints as built, arms vertical) or `on-face` (a loose part laid on its largest planar face).
// A body's *hull prism* is the convex hull of its XY footprint (of every vertex of its prismatic
// parts) times its z range; it contains the body.
// Layout rules:
//   * hull prisms of two bodies in one bed are at least `gap` apart (3-D distance);
//   * every body lies inside the bed minus `margin` on every side (floor and top included);
//   * every body of every copy is placed exactly once.
// Arrangement, in *height bands* (a layer of bodies standing on one floor, as tall as its
// tallest body) built from libnest2d bins (NFP placer, first-fit selection; footprints are convex
// hulls grown by gap/2, in integer nanometres):
//   1. the pieces, nested by libnest2d or on a grid of their footprint boxes when the grid needs
//      fewer bands;
//   2. the loose parts into the space around the pieces (pieces preloaded as fixed items), each
//      in its smallest-footprint orientation no taller than a piece (that volume is free);
//   3. the loose parts left over, laid on their largest face when that lowers them, into new
//      bands (tallest first).
// Bands are stacked in z with `gap` between them and assigned to beds first-fit decreasing by
// height, opening another bed when the stack would exceed the bed height.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "umbrella/core/geometry.hpp"
#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/fab/parts/process_profile.hpp"

namespace umbrella::fab {

struct BedOptions {
  double width_mm = -1, depth_mm = -1, height_mm = -1;  ///< build volume; < 0: the profile's bed
  double gap_mm = -1;    ///< smallest distance between bodies; < 0: profile bed_gap_mm
  double margin_mm = 0;  ///< bodies to every bed wall, floor and top, mm
  int copies = 1;        ///< copies of the whole design (piece + loose parts)
  std::vector<double> rotations_deg{0, 90, 180, 270};  ///< rotations about z libnest2d may try
  bool lay_flat = true;   ///< let loose parts lie on their largest face when that lowers them
  bool spacers = true;    ///< print the spacers with the piece
  double accuracy = 0.3;  ///< libnest2d NFP placer search quality in (0, 1]
  /// Throws InvalidInput naming the bad field (--bed, --gap, --margin, --copies, --rotations).
  void validate() const;
};

/// One kind of printed body (the same for every copy).
struct BedBody {
  std::string name;                ///< "piece" or the loose part's name ("U012/spacer")
  std::vector<std::string> parts;  ///< part names it is made of
  double volume_mm3 = 0;           ///< analytic volume (Part::analytic_volume summed)
};

struct BedPlacement {
  int body = 0;  ///< index into BedLayout::bodies
  int copy = 1;  ///< copy number, 1-based (a label like U012, not an index)
  int bed = 0, band = 0;
  std::string orientation = "as-built";         ///< O of the header comment: "as-built" or "on-face"
  double rotation_deg = 0;                      ///< about z, after the orientation
  core::Mat3 matrix = core::Mat3::Identity();   ///< M = Rz(rotation_deg) · O
  core::Vec3 translation = core::Vec3::Zero();  ///< bed = M · rest + translation, mm
  core::Vec3 lo = core::Vec3::Zero(), hi = lo;  ///< placed axis-aligned bounds, mm
};

struct BedBand {
  int bed = 0;
  double z0_mm = 0, height_mm = 0;  ///< floor of the band and its tallest body
  std::vector<int> placements;      ///< indices into BedLayout::placed
};

struct BedInfo {
  std::vector<int> bands;     ///< indices into BedLayout::bands, bottom to top
  double used_height_mm = 0;  ///< top of the highest body above the floor
  double parts_volume_mm3 = 0;
  double density_used = 0;  ///< parts volume / (width · depth · used height)
  double density_full = 0;  ///< parts volume / (width · depth · height)
  std::string stl, svg;     ///< files written (empty until write_bed_layout)
  std::string threemf;      ///< bedNN.3mf, one object per placement (empty until write_bed_layout)
};

struct BedLayout {
  std::string design, profile;
  double width_mm = 0, depth_mm = 0, height_mm = 0, gap_mm = 0, margin_mm = 0;
  int copies = 0;
  std::vector<BedBody> bodies;
  std::vector<BedPlacement> placed;
  std::vector<BedBand> bands;
  std::vector<BedInfo> beds;
  double parts_volume_mm3 = 0;
  double density_used = 0;  ///< all parts / Σ used bed volumes
  double density_full = 0;  ///< all parts / (beds × full bed volume)
  double nest_seconds = 0;
  int triangles = 0;  ///< written STL triangles (write_bed_layout)
};

/// Arranges `copies` copies of the design in beds. Throws InvalidInput for a non-SLS profile or a
/// body that fits no bed (naming it and its size), Error when the validator rejects the result.
BedLayout arrange_sls_bed(const PartSet& parts, const ProcessProfile& profile, const BedOptions& options);

/// The simple baseline every arrangement must beat (tests, `bench layout`): the bodies' axis-aligned
/// boxes as built (no rotation, no laying down), tallest first, filled into shelves (rows along x,
/// `gap` apart, rows stacked along y) in layers as tall as their first box; layers stacked in
/// order with `gap` between them, a new bed when the next layer does not fit. The result is a real
/// layout (validated with validate_bed, timed in nest_seconds). Throws InvalidInput naming a body
/// whose box does not fit the bed.
BedLayout shelf_pack_bed_baseline(const PartSet& parts, const ProcessProfile& profile,
                                  const BedOptions& options);

/// Independent check (recomputes every hull prism from the parts and the placement matrices):
/// matrices are rotations, each body of each copy placed once, everything inside the bed minus
/// margin, hull prisms of one bed ≥ gap apart. Throws umbrella::Error naming the bodies and copies.
void validate_bed(const PartSet& parts, const BedLayout& layout);

/// Convex hull of a placed body's XY footprint (CCW, mm) and its z range.
struct HullPrism {
  io::Polygon2 hull;
  double z0 = 0, z1 = 0;
};
HullPrism placed_hull_prism(const PartSet& parts, const BedLayout& layout, const BedPlacement& placement);

/// "piece #2", "U012/spacer #1".
std::string placement_label(const BedLayout& layout, const BedPlacement& placement);

/// The placement's object name in bedNN.3mf and bed.json: "copy2/piece", "copy1/U012/spacer"
/// (unique in a layout: one body of each copy).
std::string placement_object_name(const BedLayout& layout, const BedPlacement& placement);

/// SVG top view of one bed (bodies' footprints coloured by band, with their names).
std::string bed_svg(const BedLayout& layout, const PartSet& parts, int bed);

/// Writes bedNN.stl (binary, mm: every part meshed with the profile's deflections and checked
/// watertight, then placed), bedNN.3mf (the same triangles, unit millimetre, one object per
/// placement named by placement_object_name) and bedNN.svg per bed and bed.json into `dir`,
/// atomically.
void write_bed_layout(const PartSet& parts, const ProcessProfile& profile, BedLayout& layout,
                      const std::string& dir);

/// bed.json contents, and back (for checking a layout file with validate_bed).
nlohmann::json bed_layout_to_json(const BedLayout& layout);
BedLayout bed_layout_from_json(const nlohmann::json& j);

}  // namespace umbrella::fab
