// The topology builder must reproduce the reference designs' local geometry exactly (method-notes
// §1.2–§1.5): rebuilt from the reference footprint, heights and σ, every joint must match a
// reference joint (up to joint order) in label, kind, position, frame, owners, leaves, offsets,
// segment normals and segment orientation.
#include <gtest/gtest.h>

#include <map>

#include "umbrella/core/design.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/heights.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/design/topology.hpp"

namespace umbrella::design {
namespace {
using core::Design;
using core::Vec3;

Design reference(const std::string& file) {
  return import_reference_file(std::string(UMBRELLA_DATA_DIR) + "/" + file);
}

TopologyInput input_from(const Design& ref) {
  TopologyInput in;
  in.footprint = ref.footprint;
  for (const auto& u : ref.umbrellas) {
    in.top_heights.push_back(u.top_height);
    in.bottom_heights.push_back(u.bottom_height);
    in.scale_factors.push_back(u.scale_factor);
  }
  return in;
}

/// Index of the joint of `d` at position p (positions are unique in an umbrella mesh).
int joint_at(const Design& d, const Vec3& p, double tol) {
  int found = -1;
  for (int j = 0; j < static_cast<int>(d.joints.size()); ++j)
    if ((d.joints[j].position - p).norm() < tol) {
      EXPECT_EQ(found, -1) << "two joints at the same position";
      found = j;
    }
  return found;
}

struct LeafEntry {
  std::string label;
  Vec3 offset, normal;
  int other;  // matched reference index of the other end
  bool starts_here;
};

std::vector<LeafEntry> leaf(const Design& d, int j, const std::vector<core::LeafAttachment>& atts,
                            const std::vector<int>& to_ref) {
  std::vector<LeafEntry> out;
  for (const auto& a : atts) {
    const auto& s = d.segments[a.segment];
    const int other = s.joints[0] == j ? s.joints[1] : s.joints[0];
    out.push_back({s.label, a.offset, s.normal, to_ref.empty() ? other : to_ref[other], s.joints[0] == j});
  }
  std::sort(out.begin(), out.end(), [](const LeafEntry& a, const LeafEntry& b) {
    return std::tie(a.label, a.other) < std::tie(b.label, b.other);
  });
  return out;
}

void expect_same_leaf(const std::vector<LeafEntry>& got, const std::vector<LeafEntry>& want,
                      const std::string& where) {
  ASSERT_EQ(got.size(), want.size()) << where;
  for (std::size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].label, want[k].label) << where;
    EXPECT_EQ(got[k].other, want[k].other)
        << where << ": segment " << got[k].label << " ends at a different joint";
    EXPECT_EQ(got[k].starts_here, want[k].starts_here)
        << where << ": segment " << got[k].label << " orientation";
    EXPECT_LT((got[k].offset - want[k].offset).norm(), 1e-6)
        << where << ": offset of " << got[k].label << " is " << got[k].offset.transpose() << ", reference "
        << want[k].offset.transpose();
    EXPECT_LT((got[k].normal - want[k].normal).norm(), 1e-6) << where << ": normal of " << got[k].label;
  }
}

void expect_reproduces(const std::string& file) {
  const Design ref = reference(file);
  const Design gen = build_topology(input_from(ref), ref.params, "rebuilt");
  EXPECT_NO_THROW(core::validate(gen));
  ASSERT_EQ(gen.joints.size(), ref.joints.size());
  ASSERT_EQ(gen.segments.size(), ref.segments.size());
  ASSERT_EQ(gen.umbrellas.size(), ref.umbrellas.size());
  for (std::size_t u = 0; u < ref.umbrellas.size(); ++u)
    EXPECT_EQ(gen.umbrellas[u].flip, ref.umbrellas[u].flip) << "flip bit of umbrella " << u;

  std::vector<int> to_ref(gen.joints.size(), -1);
  for (std::size_t j = 0; j < gen.joints.size(); ++j) {
    to_ref[j] = joint_at(ref, gen.joints[j].position, 1e-6);
    ASSERT_GE(to_ref[j], 0) << "generated joint " << j << " (" << gen.joints[j].label << " of umbrella "
                            << gen.joints[j].umbrellas[0] << ") at " << gen.joints[j].position.transpose()
                            << " has no reference joint";
  }
  for (std::size_t j = 0; j < gen.joints.size(); ++j) {
    const auto& g = gen.joints[j];
    const int r = to_ref[j];
    const auto& w = ref.joints[r];
    const std::string where = file + " joint " + std::to_string(r) + " (" + w.label + ")";
    EXPECT_EQ(g.label, w.label) << where;
    EXPECT_EQ(g.kind, w.kind) << where;
    EXPECT_EQ(g.umbrellas, w.umbrellas) << where;
    EXPECT_LT((g.frame.b - w.frame.b).norm(), 1e-9) << where << ": bisector";
    EXPECT_LT((g.frame.n - w.frame.n).norm(), 1e-9)
        << where << ": normal " << g.frame.n.transpose() << " vs " << w.frame.n.transpose();
    EXPECT_EQ(g.boundary, w.boundary) << where;
    expect_same_leaf(leaf(gen, static_cast<int>(j), g.leaf_a, to_ref), leaf(ref, r, w.leaf_a, {}),
                     where + " leaf A");
    expect_same_leaf(leaf(gen, static_cast<int>(j), g.leaf_b, to_ref), leaf(ref, r, w.leaf_b, {}),
                     where + " leaf B");
  }
  for (std::size_t s = 0; s < gen.segments.size(); ++s)
    EXPECT_NEAR(
        core::segment_rest_length(gen, static_cast<int>(s)),
        core::segment_rest_length(ref,
                                  [&] {
                                    // the reference segment joining the matched joints
                                    for (std::size_t t = 0; t < ref.segments.size(); ++t)
                                      if (ref.segments[t].joints[0] == to_ref[gen.segments[s].joints[0]] &&
                                          ref.segments[t].joints[1] == to_ref[gen.segments[s].joints[1]])
                                        return static_cast<int>(t);
                                    ADD_FAILURE() << "segment " << s
                                                  << " has no reference segment with the same orientation";
                                    return 0;
                                  }()),
        1e-6);
}

TEST(Topology, ReproducesTheReferenceDomeJointByJoint) {
  expect_reproduces("hemisphere_5t.json.gz");
}
TEST(Topology, ReproducesTheReferenceSaddleJointByJoint) {
  expect_reproduces("saddle_5t.json.gz");
}

TEST(Topology, ReferenceHeightsFollowTheScaleFactorFormula) {
  // method-notes §1.5: H_full(σ) reproduces every umbrella of the reference dome to 0.01 mm.
  const Design ref = reference("hemisphere_5t.json.gz");
  for (std::size_t u = 0; u < ref.umbrellas.size(); ++u)
    EXPECT_NEAR(0.5 * full_height_from_scale(ref.umbrellas[u].scale_factor, ref.params),
                ref.umbrellas[u].top_height, 0.01)
        << "umbrella " << u;
  double smin = 1e9;
  for (const auto& u : ref.umbrellas) smin = std::min(smin, u.scale_factor);
  EXPECT_NEAR(min_height_scale(ref.params), smin, 1e-3);
}

TEST(Topology, BoundaryArmsKeepAddsValenceTwoXJoints) {
  const Design ref = reference("hemisphere_5t.json.gz");
  TopologyInput in = input_from(ref);
  in.boundary_arms = BoundaryArms::Keep;
  in.lift = [](const core::Vec2& p) { return Vec3(p.x(), p.y(), 1.0); };
  const Design gen = build_topology(in, ref.params);
  EXPECT_NO_THROW(core::validate(gen));
  const std::size_t rigid_in_ref = ref.count(core::JointKind::PlateEdgeRigid);
  EXPECT_EQ(gen.count(core::JointKind::PlateEdgeRigid), 0u);
  int boundary = 0;
  for (const auto& j : gen.joints)
    if (j.kind == core::JointKind::XJoint && j.boundary) {
      ++boundary;
      EXPECT_EQ(j.valence(), 2);
      EXPECT_NEAR(j.position.z(), 0.0, 1e-12);
      ASSERT_TRUE(j.target.has_value());
    }
  EXPECT_EQ(static_cast<std::size_t>(2 * boundary), rigid_in_ref);  // one PT + one PB per open edge
  // Boundary arms are vertical at rest (a_j = a), like interior arms: rest length H − t/2.
  for (std::size_t s = 0; s < gen.segments.size(); ++s) {
    const auto& seg = gen.segments[s];
    if (seg.kind != core::SegmentKind::Arm) continue;
    const auto& jt = gen.joints[seg.joints[0]];
    const int u = jt.umbrellas[0];
    if (seg.label == "TA") {
      EXPECT_NEAR(core::segment_rest_length(gen, static_cast<int>(s)), gen.umbrellas[u].top_height - 1.5,
                  1e-9);
    }
  }
}

TEST(Topology, RejectsFootprintsOfTheWrongSize) {
  const Design ref = reference("hemisphere_5t.json.gz");
  TopologyInput in = input_from(ref);
  for (auto& v : in.footprint.vertices) v *= 1.1;
  try {
    build_topology(in, ref.params);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "the rest footprint edge must be m + 2√3·margin (+ √3·t with pivots) = 35.19"),
              std::string::npos)
        << e.what();
  }
}

TEST(Topology, RejectsClockwiseFootprintFaces) {
  const Design ref = reference("hemisphere_5t.json.gz");
  TopologyInput in = input_from(ref);
  std::swap(in.footprint.faces[3][1], in.footprint.faces[3][2]);
  EXPECT_THROW(
      {
        try {
          build_topology(in, ref.params);
        } catch (const InvalidInput& e) {
          EXPECT_STREQ(e.what(), "footprint face 3 is not counter-clockwise");
          throw;
        }
      },
      InvalidInput);
}

}  // namespace
}  // namespace umbrella::design
