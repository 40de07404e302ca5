// Import of the authors' reference designs (method-notes §1): counts, joint order, millimetre
// scaling, rest heights, and a one-line message naming the problem for every kind of bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella_test/gzip.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::design {
namespace {
using core::Design;
using core::JointKind;
using core::SegmentKind;
using nlohmann::json;

std::string data_file(const std::string& name) {
  return std::string(UMBRELLA_DATA_DIR) + "/" + name;
}

/// The raw reference dict, parsed once per process.
const json& raw(const std::string& name) {
  static std::map<std::string, json> cache;
  auto it = cache.find(name);
  if (it == cache.end())
    it = cache.emplace(name, json::parse(core::read_file_maybe_gzip(data_file(name)))).first;
  return it->second;
}
const Design& imported(const std::string& name) {
  static std::map<std::string, Design> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, import_reference_file(data_file(name))).first;
  return it->second;
}

// ---- the two bundled designs ------------------------------------------------------------------
struct Expected {
  const char* file;
  std::size_t umbrellas, joints, segments;
};
class ReferenceDesign : public ::testing::TestWithParam<Expected> {
 protected:
  const Design& d() const { return imported(GetParam().file); }
  const json& r() const { return raw(GetParam().file); }
  double D() const { return r().at("bbox_diagonal").get<double>(); }
};

TEST_P(ReferenceDesign, Counts) {
  EXPECT_EQ(d().umbrellas.size(), GetParam().umbrellas);
  EXPECT_EQ(d().joints.size(), GetParam().joints);
  EXPECT_EQ(d().segments.size(), GetParam().segments);
  // Every umbrella has 2 plate centres and 6 arms; each X-joint joins 4 arm halves.
  EXPECT_EQ(d().count(JointKind::PlateCenter), 2 * GetParam().umbrellas);
  EXPECT_EQ(d().count(SegmentKind::Plate), 6 * GetParam().umbrellas);
  EXPECT_EQ(d().count(SegmentKind::Arm), 4 * d().count(JointKind::XJoint));
  EXPECT_EQ(d().count(JointKind::TJoint), d().count(SegmentKind::Arm));
}

TEST_P(ReferenceDesign, JointAndSegmentOrderIsKeptAndScaledToMillimetres) {
  const json& v = r().at("vertices");
  ASSERT_EQ(v.size(), d().joints.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    const core::Vec3 expected(v[i][0].get<double>(), v[i][1].get<double>(), v[i][2].get<double>());
    EXPECT_TRUE(d().joints[i].position == D() * expected) << "joint " << i;
    EXPECT_EQ(d().joints[i].label, r().at("v_labels")[i].get<std::string>()) << "joint " << i;
  }
  const json& e = r().at("edges");
  for (std::size_t s = 0; s < e.size(); ++s) {
    EXPECT_EQ(d().segments[s].joints[0], e[s][0].get<int>()) << "segment " << s;
    EXPECT_EQ(d().segments[s].joints[1], e[s][1].get<int>()) << "segment " << s;
  }
}

TEST_P(ReferenceDesign, ScaleIsRecorded) {
  EXPECT_EQ(d().source.kind, "reference-import");
  EXPECT_EQ(d().source.reference_scale_mm, D());
  // Normalised vertices have a bounding-box diagonal of 1, so ours is bbox_diagonal mm.
  EXPECT_NEAR(d().rest_bbox_diagonal(), D(), 1e-9 * D());
  EXPECT_NEAR(d().params.thickness, 3.0, 1e-9);
  EXPECT_NEAR(d().params.width, 5.0, 1e-9);
  EXPECT_NEAR(d().params.plate_edge, 30.0, 1e-9);
  EXPECT_TRUE(d().params.pivots);
  EXPECT_EQ(d().params.target_spacing_factor, 5.0);
}

TEST_P(ReferenceDesign, PlateCentresSitAtTheHeights) {
  for (std::size_t u = 0; u < d().umbrellas.size(); ++u) {
    const auto& um = d().umbrellas[u];
    const auto& top = d().joints[um.top_joint];
    const auto& bottom = d().joints[um.bottom_joint];
    EXPECT_EQ(top.label, "OT");
    EXPECT_EQ(bottom.label, "OB");
    EXPECT_EQ(top.umbrellas, std::vector<int>{static_cast<int>(u)});
    EXPECT_EQ(top.position.z(), um.top_height) << "umbrella " << u;
    EXPECT_EQ(bottom.position.z(), -um.bottom_height) << "umbrella " << u;
    EXPECT_GT(um.top_height, 30.0);
    EXPECT_LT(um.top_height, 80.0);
    // Top and bottom plates share the umbrella axis at rest.
    EXPECT_NEAR((top.position - bottom.position).head<2>().norm(), 0.0, 1e-9) << "umbrella " << u;
  }
}

TEST_P(ReferenceDesign, XJointsLieInThePlaneZEqualsZero) {
  for (const auto& j : d().joints)
    if (j.kind == JointKind::XJoint) {
      EXPECT_NEAR(j.position.z(), 0.0, 1e-9);
    }
}

TEST_P(ReferenceDesign, ArmRestLengthIsPlateHeightMinusHalfThickness) {
  const Design& des = d();
  const double t = des.params.thickness;
  int arms = 0;
  for (int s = 0; s < static_cast<int>(des.segments.size()); ++s) {
    const auto& seg = des.segments[s];
    if (seg.kind != SegmentKind::Arm) continue;
    ++arms;
    // TA runs [PT of u, X-joint], ANB runs [X-joint, PB of the neighbour] (method-notes §1.2).
    const int tj = seg.label == "TA" ? seg.joints[0] : seg.joints[1];
    const auto& tjoint = des.joints[tj];
    ASSERT_EQ(tjoint.kind, JointKind::TJoint) << "arm " << s;
    ASSERT_EQ(tjoint.label, seg.label == "TA" ? "PT" : "PB") << "arm " << s;
    const auto& um = des.umbrellas[tjoint.umbrellas.at(0)];
    const double H = seg.label == "TA" ? um.top_height : um.bottom_height;
    EXPECT_NEAR(core::segment_rest_length(des, s), H - 0.5 * t, 1e-9) << "arm " << s;
    // The hinge sits on the plate face nearest the X plane: z = ±(H - t/2).
    EXPECT_NEAR(std::abs(tjoint.position.z()), H - 0.5 * t, 1e-9) << "T-joint " << tj;
    // Vertical: both terminal-edge midpoints share x and y.
    core::Vec3 ends[2];
    for (int e = 0; e < 2; ++e) {
      const auto& j = des.joints[seg.joints[e]];
      for (const auto* leaf : {&j.leaf_a, &j.leaf_b})
        for (const auto& a : *leaf)
          if (a.segment == s) ends[e] = j.position + a.offset;
    }
    EXPECT_NEAR((ends[1] - ends[0]).head<2>().norm(), 0.0, 1e-9) << "arm " << s;
  }
  EXPECT_GT(arms, 0);
}

TEST_P(ReferenceDesign, TargetsAndFootprintAreImported) {
  EXPECT_EQ(d().footprint.faces.size(), d().umbrellas.size());
  EXPECT_EQ(d().target.vertices.size(), r().at("target_v").size());
  EXPECT_EQ(d().target.faces.size(), r().at("target_f").size());
  std::size_t with_target = 0;
  for (const auto& j : d().joints) with_target += j.target.has_value();
  EXPECT_EQ(with_target, d().count(JointKind::XJoint));
  for (const auto& u : d().umbrellas) EXPECT_TRUE(u.plate_target.has_value());
}

INSTANTIATE_TEST_SUITE_P(Bundled, ReferenceDesign,
                         ::testing::Values(Expected{"hemisphere_5t.json.gz", 37, 344, 414},
                                           Expected{"saddle_5t.json.gz", 32, 297, 356}),
                         [](const auto& info) {
                           return std::string(info.param.umbrellas == 37 ? "Dome" : "Saddle");
                         });

// ---- bad input: a one-line message naming the problem ----------------------------------------
std::string import_error(const json& r) {
  try {
    import_reference(r, "test.json");
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "(no error)";
}
std::string file_error(const std::string& path) {
  try {
    import_reference_file(path);
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "message is not one line: " << msg;
    EXPECT_EQ(msg.rfind(path, 0), 0u) << "message does not start with the file name: " << msg;
    return msg;
  }
  return "(no error)";
}
#define EXPECT_CONTAINS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

class BadReference : public ::testing::Test {
 protected:
  json r = raw("hemisphere_5t.json.gz");
  test::TempDir tmp;
};

TEST_F(BadReference, UnchangedDictIsAccepted) {
  EXPECT_EQ(import_error(r), "(no error)");
}

TEST_F(BadReference, MissingKey) {
  for (const char* k :
       {"vertices", "edges", "ghost_normals", "bbox_diagonal", "plate_correspondence", "target_v"}) {
    json m = r;
    m.erase(k);
    EXPECT_CONTAINS(import_error(m), std::string("missing key \"") + k + "\"");
  }
}

TEST_F(BadReference, WrongArraySizes) {
  r["v_labels"].erase(r["v_labels"].size() - 1);
  EXPECT_CONTAINS(import_error(r), "\"v_labels\" has 343 entries, expected 344");
  r = raw("hemisphere_5t.json.gz");
  r["segment_normals"].push_back({0.0, 0.0, 1.0});
  EXPECT_CONTAINS(import_error(r), "\"segment_normals\" has 415 entries, expected 414");
  r = raw("hemisphere_5t.json.gz");
  r["scale_factors"].erase(0);
  EXPECT_CONTAINS(import_error(r), "\"scale_factors\" has 36 entries, expected 37");
}

TEST_F(BadReference, WrongVectorLength) {
  r["vertices"][10] = {0.1, 0.2};
  EXPECT_CONTAINS(import_error(r), "vertices[10] is not a 3-vector");
}

TEST_F(BadReference, MismatchedOffsetList) {
  r["midpoint_offsets_A"][0].erase(0);
  EXPECT_CONTAINS(import_error(r), "A_segments[0] and midpoint_offsets_A[0] differ in length");
}

TEST_F(BadReference, NonFiniteNumberInParsedDict) {
  r["vertices"][5][1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_CONTAINS(import_error(r), "vertices[5] is not finite");
  r = raw("hemisphere_5t.json.gz");
  r["thickness"] = std::numeric_limits<double>::infinity();
  EXPECT_CONTAINS(import_error(r), "\"thickness\" is not finite");
}

// Python's json module writes NaN / Infinity as bare words; we must say so, not "parse error".
std::string with_literal(json r, const char* key, const std::string& literal) {
  r[key][5][1] = "@@LITERAL@@";
  std::string text = r.dump();
  const std::string marker = "\"@@LITERAL@@\"";
  text.replace(text.find(marker), marker.size(), literal);
  return text;
}

TEST_F(BadReference, PythonNaNLiteralInGzipFile) {
  const std::string path = tmp.file("nan.json.gz");
  test::write_gzip(path, with_literal(r, "vertices", "NaN"));
  const std::string msg = file_error(path);
  EXPECT_CONTAINS(msg, "non-finite number (NaN)");
  EXPECT_CONTAINS(msg, "in \"vertices\"");
}

TEST_F(BadReference, PythonInfinityLiteralsInPlainFile) {
  for (const std::string lit : {"Infinity", "-Infinity"}) {
    const std::string path = tmp.file("inf.json");
    test::write_text(path, with_literal(r, "midpoint_offsets_B", lit));
    const std::string msg = file_error(path);
    EXPECT_CONTAINS(msg, "non-finite number (" + lit + ")");
    EXPECT_CONTAINS(msg, "in \"midpoint_offsets_B\"");
  }
}

TEST_F(BadReference, NaNInsideAStringIsNotMistakenForALiteral) {
  const std::string path = tmp.file("broken.json");
  test::write_text(path, "{\"v_labels\": [\"NaN\", \"Infinity\"], \"x\": [1, 2,");
  const std::string msg = file_error(path);
  EXPECT_CONTAINS(msg, "not valid JSON");
}

TEST_F(BadReference, EdgeNamingMissingJoint) {
  r["edges"][7][1] = 344;
  EXPECT_CONTAINS(import_error(r), "edges[7] names joint 344 but there are 344");
  r = raw("hemisphere_5t.json.gz");
  r["edges"][0][0] = -1;
  EXPECT_CONTAINS(import_error(r), "edges[0] names joint -1 but there are 344");
}

TEST_F(BadReference, LeafNamingMissingSegment) {
  r["A_segments"][0][1] = 5000;
  EXPECT_CONTAINS(import_error(r), "A_segments[0] names segment 5000 but there are 414");
}

TEST_F(BadReference, LeafNamingForeignSegment) {
  r["A_segments"][0][1] = 100;  // segment 100 does not touch joint 0
  EXPECT_CONTAINS(import_error(r), "A_segments[0] lists segment 100");
}

TEST_F(BadReference, UnknownLabel) {
  r["v_labels"][8] = "ZZ";
  EXPECT_CONTAINS(import_error(r), "v_labels[8] = \"ZZ\" is not a known joint label");
}

TEST_F(BadReference, StringWhereANumberBelongs) {
  r["bbox_diagonal"] = "263";
  EXPECT_CONTAINS(import_error(r), "\"bbox_diagonal\" is not a number");
}

TEST_F(BadReference, NotAnObject) {
  EXPECT_CONTAINS(import_error(json::array({1, 2})), "not a JSON object");
}

TEST_F(BadReference, NotJson) {
  const std::string path = tmp.file("notes.json");
  test::write_text(path, "these are not the droids\n");
  EXPECT_CONTAINS(file_error(path), "not valid JSON");
  test::write_text(path, "");
  EXPECT_CONTAINS(file_error(path), "not valid JSON");
}

TEST_F(BadReference, TruncatedGzip) {
  const std::string bytes = test::read_text(data_file("hemisphere_5t.json.gz"));
  const std::string path = tmp.file("cut.json.gz");
  test::write_text(path, bytes.substr(0, bytes.size() / 2));
  EXPECT_CONTAINS(file_error(path), "truncated gzip file");
}

TEST_F(BadReference, GzNameButNotGzip) {
  const std::string path = tmp.file("plain.json.gz");
  test::write_text(path, r.dump());
  EXPECT_CONTAINS(file_error(path), "not a gzip file");
}

TEST_F(BadReference, MissingFile) {
  const std::string path = tmp.file("nope.json.gz");
  EXPECT_CONTAINS(file_error(path), "no such file");
  EXPECT_THROW(import_reference_file(path), IoError);
}

TEST_F(BadReference, FileErrorsCarryTheFileName) {
  r["edges"][3][0] = 1000;
  const std::string path = tmp.file("bad-edge.json");
  test::write_text(path, r.dump());
  EXPECT_CONTAINS(file_error(path), "edges[3] names joint 1000");
}

TEST_F(BadReference, PlainJsonFileIsAccepted) {
  const std::string path = tmp.file("dome.json");
  test::write_text(path, r.dump());
  const Design d = import_reference_file(path);
  EXPECT_EQ(d.joints.size(), 344u);
  EXPECT_EQ(d.name, "dome.json");
}

}  // namespace
}  // namespace umbrella::design
