#pragma once
// The umbrella design model (paper §3.1, §3.3; method-notes §1). One Design is everything the
// simulator, the optimiser and the fabrication code need: topology, rest (fabrication) geometry,
// cross-sections, materials, heights and the target surface. All lengths are millimetres.
//
// Rest-state conventions (method-notes §1.5): X-joints lie in the plane z = 0; the top plate
// centre of umbrella u sits at z = +H^t_u and the bottom one at z = -H^b_u (plate mid-planes).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::core {

/// Joint roles. PlateCenter and PlateEdgeRigid are rigid (no opening angle); TJoint hinges an
/// arm on a plate edge; XJoint hinges the two crossing beams of a scissor pair.
enum class JointKind { PlateCenter, PlateEdgeRigid, TJoint, XJoint };
const char* to_string(JointKind k);
JointKind joint_kind_from_string(const std::string& s);  // throws InvalidInput

enum class SegmentKind { Arm, Plate };
const char* to_string(SegmentKind k);
SegmentKind segment_kind_from_string(const std::string& s);

/// A rod terminal edge rigidly bound to a hinge leaf.
struct LeafAttachment {
  int segment = -1;            ///< index into Design::segments
  Vec3 offset = Vec3::Zero();  ///< rest vector from joint position to the terminal-edge midpoint, mm
};

/// Opening-angle bounds of a hinge, radians (X: [0, π], T: [0, π/2]; paper §4).
struct AngleBounds {
  double lo = 0.0;
  double hi = 0.0;
};

struct Joint {
  JointKind kind = JointKind::PlateCenter;
  std::string label;             ///< reference label: OT, OB, PT, PB, AAM
  Vec3 position = Vec3::Zero();  ///< rest position, mm
  Frame frame;                   ///< b = ghost bisector, n = hinge axis (plate normal for centres)
  double alpha = 0.0;            ///< rest opening angle, rad (0 = fabrication state)
  std::vector<int> umbrellas;    ///< owning umbrella(s): centre/plate edge: [owner(, neighbour)]; X: [u1, u2]
  std::vector<LeafAttachment> leaf_a, leaf_b;
  std::optional<Vec3> target;  ///< m̄: lifted position on the target (X-joints), mm
  bool boundary = false;       ///< a valence-2 X-joint of a boundary arm (projects to ∂S)
  AngleBounds bounds;

  bool rigid() const { return kind == JointKind::PlateCenter || kind == JointKind::PlateEdgeRigid; }
  int valence() const { return static_cast<int>(leaf_a.size() + leaf_b.size()); }
};

struct Segment {
  std::array<int, 2> joints{-1, -1};  ///< start and end joint
  SegmentKind kind = SegmentKind::Arm;
  std::string label;            ///< PT, PB (plates), TA, ANB (arms)
  Vec3 normal = Vec3::UnitZ();  ///< d2: the cross-section thickness direction, ⟂ tangent
  double width = 5.0;           ///< cross-section width, mm
  double thickness = 3.0;       ///< cross-section thickness (along normal), mm
  int material = 0;             ///< index into Design::materials
};

struct Material {
  std::string name;
  double young_modulus = 1400.0;  ///< MPa (= N/mm²)
  double poisson_ratio = 0.35;
  double density = 900.0;  ///< kg/m³ (only used when gravity is enabled)
};

struct Umbrella {
  int top_joint = -1;                   ///< plate-centre joint of the top plate (OT)
  int bottom_joint = -1;                ///< plate-centre joint of the bottom plate (OB)
  double top_height = 0;                ///< H^t: X-plane to top plate mid-plane, mm
  double bottom_height = 0;             ///< H^b, mm
  double scale_factor = 1;              ///< conformal scale factor σ (dimensionless)
  bool flip = false;                    ///< checkerboard colour (side of the beam the X hinge lies on)
  std::optional<Vec3> plate_target;     ///< target of ½(q_t + q_b), mm
  std::optional<Vec3> boundary_target;  ///< target of a boundary-arm X-joint, mm
};

/// Global construction parameters (method-notes §1.1, §1.5).
struct DesignParameters {
  double thickness = 3.0;               ///< t, mm
  double width = 5.0;                   ///< w, mm
  double plate_edge = 30.0;             ///< m, mm
  double arm_plate_edge_offset = 10.0;  ///< T-joint shift along the plate edge, mm
  double arm_joint_offset = 10.0;       ///< half spacing of the crossing beams at an X-joint, mm
  double margin = 0.0;                  ///< plate edge to footprint edge, mm
  double target_spacing_factor = 5;     ///< s / t
  double min_height = 32.0;             ///< H_min per arm, mm (paper §5.2.4: m·32/30)
  bool pivots = true;                   ///< hinge axis on the rod surface (milled); false for printing
  double target_spacing() const { return target_spacing_factor * thickness; }
};

/// Where a design came from (kept for traceability; round-trips losslessly).
struct DesignSource {
  std::string kind;               ///< "reference-import", "design", "optimize", ...
  std::string file;               ///< input file name (no directories)
  double reference_scale_mm = 0;  ///< bbox_diagonal of a reference file (its unit, in mm)
};

struct Design {
  static constexpr const char* kFormat = "umbrella-fab/design";
  static constexpr int kVersion = 1;

  std::string name;
  DesignSource source;
  DesignParameters params;
  std::vector<Material> materials;
  std::vector<Joint> joints;
  std::vector<Segment> segments;
  std::vector<Umbrella> umbrellas;
  TriangleMesh target;     ///< target surface in the deployed frame, mm
  TriangleMesh footprint;  ///< planar footprint grid; face i is umbrella i, mm

  /// Diagonal of the bounding box of the rest joint positions, mm (the simulator's length unit).
  double rest_bbox_diagonal() const;
  /// Diagonal of the target's bounding box, mm (denominator of every deviation figure).
  double target_bbox_diagonal() const;
  /// Neighbour pairs (u1 < u2) from the X-joints.
  std::vector<std::array<int, 2>> umbrella_connectivity() const;
  std::size_t count(JointKind k) const;
  std::size_t count(SegmentKind k) const;
};

/// Throws InvalidInput naming the first inconsistency (indices, sizes, NaN, unit vectors, ...).
void validate(const Design& d);

/// Height of the rest geometry: z of the top plate centre and −z of the bottom one.
struct RestHeights {
  double top = 0, bottom = 0;
};
RestHeights measured_heights(const Design& d, int umbrella);

/// Rest length of a segment: distance between its two terminal-edge midpoints, mm.
double segment_rest_length(const Design& d, int segment);

/// Moves the plates (centre and plate-edge joints) of every umbrella so that its heights become
/// (top[u], bottom[u]). Arms stay vertical, so the fabrication state stays zero-energy
/// (paper §3.3.4). Throws InvalidInput for sizes or heights below the arm offsets.
void set_heights(Design& d, const std::vector<double>& top, const std::vector<double>& bottom);

}  // namespace umbrella::core
