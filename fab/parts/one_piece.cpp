#include "umbrella/fab/parts/one_piece.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>

#include "umbrella/core/error.hpp"

namespace umbrella::fab {

namespace {

// Union-find over part indices.
struct Components {
  std::vector<int> parent;
  explicit Components(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void join(int a, int b) { parent[find(a)] = find(b); }
};

std::string plate_name(int umbrella, bool top) {
  return umbrella_label(umbrella) + (top ? "/plate-top" : "/plate-bottom");
}

// The joins the design asks for: every beam joins its arm pair to two plates (part indices).
std::vector<std::pair<int, int>> designed_joins(const PartSet& set) {
  std::map<std::string, int> index;
  for (std::size_t i = 0; i < set.parts.size(); ++i) index[set.parts[i].name] = static_cast<int>(i);
  auto at = [&](const std::string& name) {
    const auto it = index.find(name);
    UMBRELLA_REQUIRE_AS(GeometryError, it != index.end(), "one-piece: part ", name, " is missing");
    return it->second;
  };
  std::vector<std::pair<int, int>> joins;
  for (const auto& b : set.beams) {
    joins.emplace_back(at(b.part), at(plate_name(b.top_umbrella, true)));
    joins.emplace_back(at(b.part), at(plate_name(b.bottom_umbrella, false)));
  }
  return joins;
}

bool boxes_within(const core::BoundingBox& a, const core::BoundingBox& b, double d) {
  for (int k = 0; k < 3; ++k)
    if (a.lo[k] > b.hi[k] + d || b.lo[k] > a.hi[k] + d) return false;
  return true;
}

}  // namespace

std::vector<std::size_t> printed_parts(const PartSet& set) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < set.parts.size(); ++i)
    if (set.parts[i].kind != PartKind::Spacer) idx.push_back(i);
  return idx;
}

OnePiece fuse_one_piece(const PartSet& set, const std::vector<io::Solid>& solids, const OnePieceOptions& o) {
  UMBRELLA_REQUIRE(solids.size() == set.parts.size(), "fuse_one_piece: ", solids.size(), " solids for ",
                   set.parts.size(), " parts");
  const std::vector<std::size_t> printed = printed_parts(set);
  UMBRELLA_REQUIRE_AS(GeometryError, !printed.empty(), "one-piece: the design has no printed parts");
  std::vector<io::Solid> in;
  in.reserve(printed.size());
  for (std::size_t i : printed) in.push_back(solids[i]);
  const std::string what =
      (set.design_name.empty() ? std::string("umbrella-mesh") : set.design_name) + " one-piece";
  const io::FuseResult fr = io::fuse(in, o.fuse, what);

  OnePiece op;
  op.solid = fr.shape;
  op.parts = static_cast<int>(printed.size());
  op.warnings = fr.warnings;
  op.seconds_fuse = fr.seconds_fuse;
  op.seconds_unify = fr.seconds_unify;
  op.seconds_check = fr.seconds_check;
  std::vector<int> body_of(set.parts.size(), -1);
  for (const auto& b : fr.bodies) {
    OnePieceBody ob;
    ob.shells = b.shells;
    ob.volume_mm3 = b.solid.volume();
    std::vector<int> inputs = b.inputs;
    std::sort(inputs.begin(), inputs.end());
    for (int k : inputs) {
      const std::size_t pi = printed[k];
      ob.parts.push_back(set.parts[pi].name);
      ob.parts_volume_mm3 += solids[pi].volume();
      body_of[pi] = static_cast<int>(op.bodies.size());
    }
    op.volume_mm3 += ob.volume_mm3;
    op.parts_volume_mm3 += ob.parts_volume_mm3;
    op.bodies.push_back(std::move(ob));
  }

  // The design's connected structures, and the designed joins the geometry does not make.
  Components comp(set.parts.size());
  for (const auto& [a, b] : designed_joins(set)) {
    comp.join(a, b);
    if (body_of[a] != body_of[b]) op.unjoined.push_back(set.parts[a].name + " " + set.parts[b].name);
  }
  std::vector<int> roots;
  for (std::size_t i : printed) roots.push_back(comp.find(static_cast<int>(i)));
  std::sort(roots.begin(), roots.end());
  op.designed_bodies = static_cast<int>(std::unique(roots.begin(), roots.end()) - roots.begin());
  return op;
}

nlohmann::json OnePiece::to_json() const {
  nlohmann::json bj = nlohmann::json::array();
  for (const auto& b : bodies)
    bj.push_back({{"parts", b.parts.size()},
                  {"shells", b.shells},
                  {"volume_mm3", b.volume_mm3},
                  {"parts_volume_mm3", b.parts_volume_mm3}});
  return {{"parts", parts},
          {"solids", bodies.size()},
          {"designed_bodies", designed_bodies},
          {"connected_as_designed", connected_as_designed()},
          {"unjoined", unjoined},
          {"volume_mm3", volume_mm3},
          {"parts_volume_mm3", parts_volume_mm3},
          {"bodies", bj},
          {"warnings", warnings},
          {"seconds", {{"fuse", seconds_fuse}, {"unify", seconds_unify}, {"check", seconds_check}}}};
}

void ContactOptions::validate() const {
  UMBRELLA_REQUIRE(std::isfinite(near_mm) && near_mm >= 0, "contact near_mm: must be >= 0 (got ", near_mm,
                   ")");
  UMBRELLA_REQUIRE(std::isfinite(fuzzy_mm) && fuzzy_mm > 0 && fuzzy_mm < 0.1,
                   "contact fuzzy_mm: must lie in (0, 0.1) mm (got ", fuzzy_mm, ")");
}

std::vector<PartContact> part_contacts(const PartSet& set, const std::vector<io::Solid>& solids,
                                       const ContactOptions& o) {
  o.validate();
  UMBRELLA_REQUIRE(solids.size() == set.parts.size(), "part_contacts: ", solids.size(), " solids for ",
                   set.parts.size(), " parts");
  const std::vector<std::size_t> printed = printed_parts(set);
  std::vector<core::BoundingBox> boxes;
  for (std::size_t i : printed) boxes.push_back(solids[i].bounds());
  std::vector<PartContact> out;
  for (std::size_t a = 0; a < printed.size(); ++a)
    for (std::size_t b = a + 1; b < printed.size(); ++b) {
      if (!boxes_within(boxes[a], boxes[b], o.near_mm)) continue;
      const Part& pa = set.parts[printed[a]];
      const Part& pb = set.parts[printed[b]];
      const io::SolidContact c =
          io::contact(solids[printed[a]], solids[printed[b]], o.fuzzy_mm, pa.name + " / " + pb.name);
      if (c.overlap_mm3 <= 0 && c.shared_area_mm2 <= 0 && c.distance_mm > o.near_mm) continue;
      out.push_back({pa.name, pb.name, c.overlap_mm3, c.shared_area_mm2, c.distance_mm});
    }
  return out;
}

}  // namespace umbrella::fab
