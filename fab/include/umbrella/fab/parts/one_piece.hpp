#pragma once
// The one-piece SLS print (paper §6.1, Fig. 14) as one B-rep: the printed parts (plates and arm
// pairs; spacers are loose parts) united by a Boolean fuse, and the measures of how the parts meet.
//
// How the parts meet (parts.hpp): each plate's clip tongue fills the window of its beam exactly
// when slot_fit_mm = 0 (the SLS default), so a tongue and its beam touch on the window's four
// faces and do not overlap; every other pair keeps at least `clearance_mm` apart. The fuse turns
// the touching faces into material, and the assembly graph (each beam joins its arm pair to the
// top plate of its top umbrella and the bottom plate of its bottom umbrella) says which parts
// must end up in one body.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/io/step_solid.hpp"

namespace umbrella::fab {

struct OnePieceOptions {
  io::FuseOptions fuse;  ///< fuzzy value (default 1e-4 mm), gluing, face unification
};

/// One solid of the fused print.
struct OnePieceBody {
  std::vector<std::string> parts;  ///< part names, in PartSet order
  int shells = 0;                  ///< 1 unless the body encloses a void
  double volume_mm3 = 0;           ///< of the fused solid
  double parts_volume_mm3 = 0;     ///< Σ volumes of its part solids (≥ volume_mm3)
};

struct OnePiece {
  io::Solid solid;  ///< the fused print: one solid, or a compound when there are several bodies
  std::vector<OnePieceBody> bodies;
  int parts = 0;            ///< printed parts fused
  int designed_bodies = 0;  ///< connected components of the assembly graph
  /// Designed joins (arm pair, plate) whose parts ended up in different bodies: "X034/arm-pair
  /// U012/plate-top". Empty when the geometry connects exactly as the design does.
  std::vector<std::string> unjoined;
  double volume_mm3 = 0;        ///< Σ body volumes
  double parts_volume_mm3 = 0;  ///< Σ part solid volumes
  int warnings = 0;             ///< warnings of the Boolean algorithm
  double seconds_fuse = 0, seconds_unify = 0, seconds_check = 0;
  bool connected_as_designed() const {
    return unjoined.empty() && static_cast<int>(bodies.size()) == designed_bodies;
  }
  nlohmann::json to_json() const;
};

/// Indices (into set.parts) of the parts of the one-piece print: every part but the spacers.
std::vector<std::size_t> printed_parts(const PartSet& set);

/// Fuses the printed parts (`solids` from build_solids(set), one per part). Throws GeometryError
/// naming the failed step (fuse, unify, validity check) rather than returning unfused shells.
OnePiece fuse_one_piece(const PartSet& set, const std::vector<io::Solid>& solids,
                        const OnePieceOptions& options = {});

/// How two printed parts meet.
struct PartContact {
  std::string a, b;
  double overlap_mm3 = 0;      ///< volume of a ∩ b
  double shared_area_mm2 = 0;  ///< area of touching faces
  double distance_mm = 0;      ///< 0 when touching or overlapping
};

struct ContactOptions {
  double near_mm = 1.0;    ///< pairs whose bounding boxes come closer than this are measured, mm
  double fuzzy_mm = 1e-4;  ///< Boolean fuzzy value, mm
  void validate() const;   ///< throws InvalidInput naming the field
};

/// Overlap, touching area and distance of every pair of printed parts whose bounding boxes lie
/// within `near_mm` of each other (all other pairs are farther apart than that).
std::vector<PartContact> part_contacts(const PartSet& set, const std::vector<io::Solid>& solids,
                                       const ContactOptions& options = {});

}  // namespace umbrella::fab
