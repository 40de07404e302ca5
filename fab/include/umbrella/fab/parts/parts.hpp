#pragma once
// Physical parts of an umbrella mesh in its rest (fabrication) state (paper §3.1, §6.1;
// method-notes §1.5, §5). Every part is 2.5-D: a planar outline (with holes) extruded between two
// local heights, minus pockets milled from one face. That keeps analytic volumes exact and lets
// the same description drive B-rep solids (STEP/STL) and 2-D toolpaths (DXF).
//
// Part naming (stable for a given design, used in every output):
//   U012/plate-top, U012/plate-bottom  top and bottom plate of umbrella 12
//   U012/spacer                        spacer holding the target separation s of umbrella 12
//   X034/arm-pair                      the two beams crossing at X-joint number 34 (X-joints
//                                      numbered in design joint order) joined by the X flexure;
//                                      its beams are X034/beam-1 (leaf A) and X034/beam-2 (leaf B).
// A "beam" is the TA + ANB segments of one hinge leaf: one straight piece from the top plate of
// its top umbrella, through the X-joint, to the bottom plate of the neighbour (method-notes §1.3).
//
// Geometry (all mm):
//  * Beams are vertical bars of cross-section t × w (t along the segment normal, w along the
//    X-joint axis) at the rest positions of the design. Each runs from `slot_wall` above the outer
//    face of its top plate to `slot_wall` below the outer face of its bottom plate. At each plate
//    it has a window (the clip slot: w − 2·slot_wall + fit wide, plate thickness + fit high,
//    dogbones when milled) through which the plate's clip tongue passes: a friction fit (CNC) or
//    fused (SLS, fit 0). The X flexure is a bridge between the two beams, x_hinge_length high,
//    pocketed to leave hinge_thickness on the side of the X-joint's hinge axis (the design's
//    pivot side). Optional T flexures are pockets across the beam, centred on the design's T-joint
//    height unless that lies inside the plate, then right next to it.
//  * Plates are equilateral triangles parallel to the umbrella's footprint, centred on the plate
//    centre joint, mid-plane at the plate centre height (s is measured between mid-planes). Their
//    inradius is the design's m·√3/6, reduced where needed to keep `clearance` to every beam on
//    the umbrella's edges. A clip tongue per attached beam reaches from the triangle through the
//    beam's window to `slot_wall` beyond the beam; a neighbouring plate at an overlapping height
//    gets a notch (tongue + clearance) there. Closed slots in the plates were tried first: near
//    footprint vertices the walls around them collide with the neighbours' (see the report of #6).
//  * Spacers: hexagonal prisms of length s − plate thickness, standing on the inner face of the
//    bottom plate on the umbrella axis (their deployed position relative to that plate).
#include <string>
#include <vector>

#include "umbrella/core/design.hpp"
#include "umbrella/fab/parts/part_label.hpp"
#include "umbrella/fab/parts/process_profile.hpp"
#include "umbrella/io/step_solid.hpp"

namespace umbrella::fab {

enum class PartKind { PlateTop, PlateBottom, ArmPair, Spacer };
const char* to_string(PartKind k);
enum class MaterialRole { Arm, Plate, Spacer };
const char* to_string(MaterialRole m);

/// A pocket milled (or printed) from one face of a part, leaving a flexure.
struct Pocket {
  std::string kind;              ///< "x-hinge", "t-hinge" (flexures) or "spacer-socket"
  io::Region2 region;            ///< pocket area inside the part outline (local coordinates)
  io::Region2 machining_region;  ///< region extended past its open sides: what the tool clears
  double depth_mm = 0;
  bool from_positive_face = true;  ///< milled from the local z1 face (else from z0)
  /// Pocket area that really removes material: machining region ∩ outline, mm².
  double removed_area_mm2 = 0;
};

struct Part {
  std::string name;
  PartKind kind = PartKind::PlateTop;
  MaterialRole material = MaterialRole::Plate;
  int umbrella = -1;        ///< owning umbrella (plates, spacers)
  int x_joint = -1;         ///< design joint index of the X-joint (arm pairs)
  io::Region2 outline;      ///< local coordinates
  io::Placement placement;  ///< local -> world (rest state)
  double z0 = 0, z1 = 0;    ///< local extrusion range; thickness = z1 − z0
  std::vector<Pocket> pockets;
  /// Engraved ID in local coordinates (CNC profiles: label_parts; empty text when it does not fit
  /// or for SLS profiles).
  PartLabel label;
  double thickness() const { return z1 - z0; }
  /// area(outline)·thickness − Σ removed area·depth, mm³ (exact for these prismatic parts).
  double analytic_volume() const;
};

/// One physical beam of an arm pair (for the assembly map and the BOM).
struct Beam {
  std::string part;  ///< arm-pair part name
  std::string name;  ///< "X034/beam-1"
  int x_joint = -1;  ///< design joint index
  int top_umbrella = -1, bottom_umbrella = -1;
  int top_t_joint = -1, bottom_t_joint = -1;  ///< design joint indices (PT, PB)
  int top_segment = -1, bottom_segment = -1;  ///< TA and ANB segment indices
  double top_rest_length_mm = 0;              ///< design rest length of TA (X hinge to T hinge)
  double bottom_rest_length_mm = 0;           ///< design rest length of ANB
  double piece_length_mm = 0;                 ///< physical length of the piece (past both plates)
  // Rest-state placement of the beam's cross-section (for clearance checks), mm.
  core::Vec3 foot = core::Vec3::Zero();     ///< centreline point at the X-joint (z = 0)
  core::Vec3 axis = core::Vec3::UnitX();    ///< width direction (X-joint hinge axis)
  core::Vec3 normal = core::Vec3::UnitY();  ///< thickness direction
  double width_mm = 0, thickness_mm = 0;
  double z_bottom = 0, z_top = 0;  ///< extent of the piece
};

struct PartSet {
  std::string design_name;
  Process process = Process::Sls;
  std::vector<Part> parts;
  std::vector<Beam> beams;
  double spacer_length_mm = 0;
  double arm_thickness_mm = 0;
  const Part* find(const std::string& name) const;
};

struct PartOptions {
  bool spacers = true;  ///< build one spacer per umbrella
};

/// Builds every part from the rest geometry. Throws GeometryError naming the joint/part when the
/// rest state is not the zero-energy fabrication state this construction assumes (non-vertical
/// arms, beams not coplanar at an X-joint, arm too short for its flexures), InvalidInput for a
/// profile that does not fit the design (ProcessProfile::validate_for).
PartSet build_parts(const core::Design& d, const ProcessProfile& profile, const PartOptions& options = {});

/// Solids for every part (prism minus pocket prisms). Every solid is checked with
/// BRepCheck_Analyzer: an invalid one throws GeometryError naming the part.
std::vector<io::Solid> build_solids(const PartSet& parts);

std::string umbrella_label(int u);  ///< "U012"
std::string x_label(int ordinal);   ///< "X034"

/// The profile material a part is made from (arm, plate or spacer material).
const MaterialSpec& material_of(const ProcessProfile& prof, const Part& p);

}  // namespace umbrella::fab
