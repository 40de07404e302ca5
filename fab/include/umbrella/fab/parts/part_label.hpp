#pragma once
// Engraved part labels (ENGRAVE_LABEL in the CNC sheets, the part ID in the layout SVG).
//
// A label is a line of text engraved on its part's top face. It must lie inside the part, at least
// the tool radius away from the outline (and so from the holding tabs, which stand outside it),
// from every hole and from every pocket's machining region, and it turns with the part on the
// sheet. The text box is taken generously so that any CAD font fits inside it: each character
// advances kLabelAdvance · height and descenders reach kLabelDescent · height below the baseline
// (cap height = the DXF TEXT height).
//
// Placement (place_label): the free region F = outline shrunk by the clearance, minus the pockets'
// machining regions and the holes grown by it. Candidate centres lie on a grid over F, tried from
// the one deepest inside F (the largest free area) outwards; at each, the reading directions
// 0°, 90° and those of the two longest outline edges are tried. The first box inside F wins. When
// none fits, the text shrinks (1.5 → 1.2 → 1.0 mm), then the name is abbreviated ("U000/plate-
// bottom" → "U000B", "X034/arm-pair" → "X034"); when even that does not fit the label is left out.
#include <array>
#include <string>

#include "umbrella/core/geometry.hpp"

namespace umbrella::fab {

struct Part;
struct PartSet;

inline constexpr double kLabelAdvance = 1.0;  ///< character advance / text height (any CAD font)
inline constexpr double kLabelDescent = 0.3;  ///< descender below the baseline / text height

struct PartLabel {
  std::string text;                            ///< "" when no placement fits (label left out)
  core::Vec2 centre = core::Vec2::Zero();      ///< centre of the text box, mm
  core::Vec2 direction = core::Vec2::UnitX();  ///< unit reading direction
  double height_mm = 0;                        ///< cap height (DXF TEXT height), mm
  bool placed() const { return !text.empty(); }
  double width_mm() const { return static_cast<double>(text.size()) * kLabelAdvance * height_mm; }
  double box_height_mm() const { return (1 + kLabelDescent) * height_mm; }
  /// Reading angle, degrees in (−90, 90] after normalisation (see turned).
  double angle_deg() const;
  /// DXF TEXT insertion point: the left end of the baseline.
  core::Vec2 insertion() const;
  /// Corners of the text box, counter-clockwise.
  std::array<core::Vec2, 4> box() const;
};

/// The name shortened for small parts: "U000/plate-bottom" → "U000B", "U000/plate-top" → "U000T",
/// "X034/arm-pair" → "X034"; other names keep the part before '/'.
std::string abbreviated_label(const std::string& part_name);

/// Places the label of `part` (local coordinates) `clearance_mm` clear of its outline, holes and
/// pockets. Returns a label with empty text when none fits.
PartLabel place_label(const Part& part, double clearance_mm);

/// place_label for every milled part of `set` (not the spacers); a part without room for its label
/// keeps an empty one and a warning names it.
void label_parts(PartSet& set, double clearance_mm);

/// The label after the part's sheet placement: local x negated when `mirrored`, turned by
/// `rotation_deg`, moved by `offset`; the reading direction is flipped when needed so that the
/// text never reads upside down (the box is symmetric about its centre, so it covers the same area).
PartLabel placed_label(const PartLabel& local, bool mirrored, double rotation_deg, const core::Vec2& offset);

}  // namespace umbrella::fab
