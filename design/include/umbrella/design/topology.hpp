#pragma once
// Topology builder: rest (fabrication) geometry of an umbrella mesh from a planar footprint grid,
// in exactly the conventions of the authors' reference designs (method-notes §1.2–§1.5), so the
// simulator treats a generated design and an imported one alike.
//
// Per umbrella u with footprint centroid c, for each footprint edge with outward unit normal ν and
// counter-clockwise direction τ (= ν rotated by +90°), r = m√3/6 (plate inradius), R = L√3/6
// (footprint inradius), p = 1 with pivots else 0, a = arm_plate_edge_offset:
//  * OT at (c, H^t), bisector +x, normal +z; OB at (c, −H^b), bisector +x, normal −z; leaf A holds
//    the three plate rods (offset 0).
//  * PT with an arm at (c + (R − p·t/2)ν + a·τ, H^t − p·t/2): bisector −z, normal −τ; leaf A: plate rod,
//    offset (0, 0, p·t/2); leaf B: the TA arm, offset p·(t/2)·ν. PB mirrored: (c + (R − p·t/2)ν − a·τ,
//    −(H^b − p·t/2)), bisector +z, normal +τ, offsets (0, 0, −p·t/2) and p·(t/2)·ν.
//  * PT/PB without an arm (PlateEdgeRigid): at (c + Rν ± a·τ, ±H), zero offset, leaf A only.
//  * X-joint (AAM) between u1 = the larger and u2 = the smaller umbrella index: at the footprint
//    edge midpoint e shifted p·t/2 towards the flipped umbrella; bisector −z, normal τ1 (u1's edge
//    direction); leaf A: u1's beam [TA: PT(u1) -> X, ANB: X -> PB(u2)], offsets e + a_j τ1 − X; leaf
//    B: u2's beam, offsets e − a_j τ1 − X (a_j = arm_joint_offset). A beam's segment normal is the
//    outward ν of the umbrella whose top plate starts it. Arms are vertical when a_j = a.
//  * Plate rods run [centre, plate-edge joint] with normals +z (top) and −z (bottom).
//  * Flip bits: checkerboard 2-colouring of the cells, true at the smallest-σ cell.
//  * Boundary arms (keep): on a footprint edge without a neighbour, a valence-2 X-joint at e
//    shifted p·t/2 outwards (inwards for a flipped umbrella, as if the missing neighbour had the
//    opposite colour), leaf A: TA from PT(u), leaf B: ANB to PB(u) of the same umbrella, both
//    vertical at ±a_j along the edge (the "knee" of method-notes §1.6 step 4).
#include <functional>
#include <string>
#include <vector>

#include "umbrella/core/design.hpp"

namespace umbrella::design {

enum class BoundaryArms {
  Drop,  ///< footprint edges without a neighbour get no arm: rigid plate-edge joints (default)
  Keep,  ///< every such edge gets a boundary arm with a valence-2 X-joint
};
const char* to_string(BoundaryArms b);
BoundaryArms boundary_arms_from_string(const std::string& s);  // throws InvalidInput

struct TopologyInput {
  /// Planar footprint grid in rest coordinates, mm (z ignored). Face i becomes umbrella i; faces
  /// must be counter-clockwise equilateral triangles with edge rest_footprint_edge(params).
  core::TriangleMesh footprint;
  std::vector<double> top_heights, bottom_heights;  ///< H^t, H^b per umbrella, mm
  std::vector<double> scale_factors;                ///< σ per umbrella (seeds the flip bits)
  BoundaryArms boundary_arms = BoundaryArms::Drop;
  /// Optional lift f̃ from rest footprint xy to the target (mm): X-joint targets are the lifted
  /// footprint edge midpoints, plate targets the lifted cell centroids.
  std::function<core::Vec3(const core::Vec2&)> lift;
};

/// Builds the design (joints, segments, umbrellas, materials as import-reference sets them,
/// footprint). The target mesh is left empty for the caller. Throws InvalidInput naming the
/// problem (sizes, orientation, edge lengths, non-bipartite grid).
core::Design build_topology(const TopologyInput& input, const core::DesignParameters& params,
                            const std::string& name = "design");

/// Checkerboard colouring of the faces of a footprint (true at the smallest σ of each connected
/// group). Throws InvalidInput when the face graph is not 2-colourable.
std::vector<bool> checkerboard_flips(const std::vector<std::array<int, 3>>& faces,
                                     const std::vector<double>& sigma);

}  // namespace umbrella::design
