// The design file: lossless round trip and a schema check whose messages name the bad field.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "reference_designs.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::core {
namespace {
using nlohmann::json;
using test::dome;

// Exact comparisons on purpose: the file must store every double losslessly.
void expect_equal(const Vec3& a, const Vec3& b, const std::string& what) {
  EXPECT_TRUE(a == b) << what << ": " << a.transpose() << " vs " << b.transpose();
}
void expect_equal(const std::optional<Vec3>& a, const std::optional<Vec3>& b, const std::string& what) {
  ASSERT_EQ(a.has_value(), b.has_value()) << what;
  if (a) expect_equal(*a, *b, what);
}
void expect_equal(const TriangleMesh& a, const TriangleMesh& b, const std::string& what) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size()) << what;
  ASSERT_EQ(a.faces.size(), b.faces.size()) << what;
  for (std::size_t i = 0; i < a.vertices.size(); ++i) expect_equal(a.vertices[i], b.vertices[i], what);
  for (std::size_t i = 0; i < a.faces.size(); ++i) EXPECT_EQ(a.faces[i], b.faces[i]) << what << " face " << i;
}
void expect_equal(const std::vector<LeafAttachment>& a, const std::vector<LeafAttachment>& b,
                  const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].segment, b[k].segment) << what;
    expect_equal(a[k].offset, b[k].offset, what);
  }
}

void expect_designs_equal(const Design& a, const Design& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.source.kind, b.source.kind);
  EXPECT_EQ(a.source.file, b.source.file);
  EXPECT_EQ(a.source.reference_scale_mm, b.source.reference_scale_mm);
  const auto &p = a.params, &q = b.params;
  EXPECT_EQ(p.thickness, q.thickness);
  EXPECT_EQ(p.width, q.width);
  EXPECT_EQ(p.plate_edge, q.plate_edge);
  EXPECT_EQ(p.arm_plate_edge_offset, q.arm_plate_edge_offset);
  EXPECT_EQ(p.arm_joint_offset, q.arm_joint_offset);
  EXPECT_EQ(p.margin, q.margin);
  EXPECT_EQ(p.target_spacing_factor, q.target_spacing_factor);
  EXPECT_EQ(p.min_height, q.min_height);
  EXPECT_EQ(p.pivots, q.pivots);
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (std::size_t m = 0; m < a.materials.size(); ++m) {
    EXPECT_EQ(a.materials[m].name, b.materials[m].name);
    EXPECT_EQ(a.materials[m].young_modulus, b.materials[m].young_modulus);
    EXPECT_EQ(a.materials[m].poisson_ratio, b.materials[m].poisson_ratio);
    EXPECT_EQ(a.materials[m].density, b.materials[m].density);
  }
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    const Joint &x = a.joints[i], &y = b.joints[i];
    const std::string w = "joints[" + std::to_string(i) + "]";
    EXPECT_EQ(x.kind, y.kind) << w;
    EXPECT_EQ(x.label, y.label) << w;
    expect_equal(x.position, y.position, w + ".position");
    expect_equal(x.frame.b, y.frame.b, w + ".bisector");
    expect_equal(x.frame.n, y.frame.n, w + ".normal");
    EXPECT_EQ(x.alpha, y.alpha) << w;
    EXPECT_EQ(x.umbrellas, y.umbrellas) << w;
    expect_equal(x.leaf_a, y.leaf_a, w + ".leaf_a");
    expect_equal(x.leaf_b, y.leaf_b, w + ".leaf_b");
    expect_equal(x.target, y.target, w + ".target");
    EXPECT_EQ(x.boundary, y.boundary) << w;
    EXPECT_EQ(x.bounds.lo, y.bounds.lo) << w;
    EXPECT_EQ(x.bounds.hi, y.bounds.hi) << w;
  }
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (std::size_t s = 0; s < a.segments.size(); ++s) {
    const Segment &x = a.segments[s], &y = b.segments[s];
    const std::string w = "segments[" + std::to_string(s) + "]";
    EXPECT_EQ(x.joints, y.joints) << w;
    EXPECT_EQ(x.kind, y.kind) << w;
    EXPECT_EQ(x.label, y.label) << w;
    expect_equal(x.normal, y.normal, w + ".normal");
    EXPECT_EQ(x.width, y.width) << w;
    EXPECT_EQ(x.thickness, y.thickness) << w;
    EXPECT_EQ(x.material, y.material) << w;
  }
  ASSERT_EQ(a.umbrellas.size(), b.umbrellas.size());
  for (std::size_t u = 0; u < a.umbrellas.size(); ++u) {
    const Umbrella &x = a.umbrellas[u], &y = b.umbrellas[u];
    const std::string w = "umbrellas[" + std::to_string(u) + "]";
    EXPECT_EQ(x.top_joint, y.top_joint) << w;
    EXPECT_EQ(x.bottom_joint, y.bottom_joint) << w;
    EXPECT_EQ(x.top_height, y.top_height) << w;
    EXPECT_EQ(x.bottom_height, y.bottom_height) << w;
    EXPECT_EQ(x.scale_factor, y.scale_factor) << w;
    EXPECT_EQ(x.flip, y.flip) << w;
    expect_equal(x.plate_target, y.plate_target, w + ".plate_target");
    expect_equal(x.boundary_target, y.boundary_target, w + ".boundary_target");
  }
  expect_equal(a.target, b.target, "target");
  expect_equal(a.footprint, b.footprint, "footprint");
}

TEST(DesignJson, FileRoundTripIsLossless) {
  test::TempDir tmp;
  const std::string first = tmp.file("first.json"), second = tmp.file("second.json");
  write_design(dome(), first);
  const Design back = read_design(first);
  write_design(back, second);
  const std::string text1 = test::read_text(first), text2 = test::read_text(second);
  ASSERT_GT(text1.size(), 10000u);
  EXPECT_TRUE(text1 == text2) << "the two design files differ";
  expect_designs_equal(dome(), back);
  // The atomic writer leaves no temporary files behind.
  EXPECT_EQ(tmp.entries(), (std::vector<std::string>{"first.json", "second.json"}));
}

TEST(DesignJson, DocumentStatesFormatVersionAndUnits) {
  const json j = design_to_json(dome());
  EXPECT_EQ(j.at("format"), "umbrella-fab/design");
  EXPECT_EQ(j.at("version"), 1);
  EXPECT_EQ(j.at("units"), "mm");
  EXPECT_EQ(j.at("target").at("units"), "mm");
  EXPECT_EQ(j.at("joints").size(), 344u);
  EXPECT_EQ(j.at("segments").size(), 414u);
  EXPECT_EQ(j.at("umbrellas").size(), 37u);
}

TEST(DesignJson, OptionalFieldsRoundTrip) {
  // Fields the dome does not exercise: a boundary target, a boundary X-joint, no pivots.
  Design d = dome();
  d.umbrellas[3].boundary_target = Vec3(1.25, -2.5, 3.0);
  d.params.pivots = false;
  d.params.margin = 0.75;
  d.joints[8].boundary = true;
  d.joints[8].alpha = 0.125;
  const Design back = design_from_json(json::parse(design_to_json(d).dump()));
  expect_designs_equal(d, back);
}

// ---- schema check: each message names the bad field -----------------------------------------
std::string error_of(const json& j) {
  try {
    design_from_json(j);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "(no error)";
}

class DesignSchema : public ::testing::Test {
 protected:
  json j = design_to_json(dome());
};

TEST_F(DesignSchema, UnchangedDocumentIsAccepted) {
  EXPECT_EQ(error_of(j), "(no error)");
}

TEST_F(DesignSchema, MissingJointPositionNamesJointAndKey) {
  j["joints"][3].erase("position");
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("joints[3]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("position"), std::string::npos) << msg;
}

TEST_F(DesignSchema, WrongVersionIsRefused) {
  j["version"] = 2;
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("version"), std::string::npos) << msg;
  EXPECT_NE(msg.find("2"), std::string::npos) << msg;
}

TEST_F(DesignSchema, VersionMustBeAnInteger) {
  j["version"] = "1";
  EXPECT_NE(error_of(j).find("version"), std::string::npos) << error_of(j);
}

TEST_F(DesignSchema, WrongFormatStringIsRefused) {
  j["format"] = "umbrella-fab/scene";
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("format"), std::string::npos) << msg;
  EXPECT_NE(msg.find("umbrella-fab/scene"), std::string::npos) << msg;
}

TEST_F(DesignSchema, MissingFormatIsRefused) {
  j.erase("format");
  EXPECT_NE(error_of(j).find("\"format\""), std::string::npos) << error_of(j);
}

TEST_F(DesignSchema, OtherUnitsAreRefused) {
  j["units"] = "m";
  EXPECT_NE(error_of(j).find("units"), std::string::npos) << error_of(j);
}

TEST_F(DesignSchema, SegmentNamingMissingJointNamesTheSegment) {
  j["segments"][5]["joints"][1] = 9999;
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("segments[5]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("9999"), std::string::npos) << msg;
}

TEST_F(DesignSchema, StringWhereNumberBelongsNamesTheField) {
  // NaN cannot be written in JSON; a string is the closest a file can get to a non-number.
  j["joints"][7]["position"][2] = "NaN";
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("joints[7].position[2]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected a number"), std::string::npos) << msg;
}

TEST_F(DesignSchema, StringThicknessNamesParam) {
  j["params"]["thickness_mm"] = "3";
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("params.thickness_mm"), std::string::npos) << msg;
}

TEST_F(DesignSchema, WrongVectorLengthNamesTheField) {
  j["segments"][2]["normal"] = {0.0, 1.0};
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("segments[2].normal"), std::string::npos) << msg;
  EXPECT_NE(msg.find("3 numbers"), std::string::npos) << msg;
}

TEST_F(DesignSchema, UnknownJointKindNamesTheJoint) {
  j["joints"][0]["kind"] = "y_joint";
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("joints[0].kind"), std::string::npos) << msg;
  EXPECT_NE(msg.find("y_joint"), std::string::npos) << msg;
}

TEST_F(DesignSchema, UmbrellaNamingMissingJointNamesTheUmbrella) {
  j["umbrellas"][4]["top_joint"] = 500;
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("umbrellas[4]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("500"), std::string::npos) << msg;
}

TEST_F(DesignSchema, NonUnitNormalNamesTheSegment) {
  j["segments"][9]["normal"] = {0.0, 0.0, 2.0};
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("segments[9].normal"), std::string::npos) << msg;
}

TEST_F(DesignSchema, TargetFaceOutOfRangeNamesTheFace) {
  j["target"]["faces"][0][1] = 1000000;
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("target.faces[0]"), std::string::npos) << msg;
}

TEST_F(DesignSchema, NotAnObjectIsRefused) {
  EXPECT_NE(error_of(json::array({1, 2})).find("object"), std::string::npos);
}

TEST(DesignFile, NotJsonNamesTheFile) {
  test::TempDir tmp;
  const std::string path = tmp.file("broken.json");
  test::write_text(path, "{\"format\": ");
  try {
    read_design(path);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("not valid JSON"), std::string::npos) << msg;
  }
}

TEST(DesignFile, SchemaErrorsNameTheFileAndField) {
  test::TempDir tmp;
  json j = design_to_json(dome());
  j["umbrellas"][1].erase("top_height_mm");
  const std::string path = tmp.file("design.json");
  test::write_text(path, j.dump());
  try {
    read_design(path);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("umbrellas[1]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("top_height_mm"), std::string::npos) << msg;
  }
}

TEST(DesignFile, WriteRefusesAnInvalidDesignAndWritesNothing) {
  test::TempDir tmp;
  Design d = dome();
  d.joints[2].position.x() = std::numeric_limits<double>::quiet_NaN();
  const std::string path = tmp.file("design.json");
  try {
    write_design(d, path);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("joints[2].position"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(tmp.entries().empty());
}

}  // namespace
}  // namespace umbrella::core
