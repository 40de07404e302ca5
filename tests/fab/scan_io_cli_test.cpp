// Scan reading (PLY ASCII/binary, OBJ, STL), the deviation PLY, and `umbrella-fab validate` end to end.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "scan_test_support.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/point_cloud_io.hpp"

namespace umbrella {
namespace {
namespace fs = std::filesystem;
using core::Vec3;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("umbrella_scan_test_" + name + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_text(const fs::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary) << s;
}

std::string expect_invalid(const fs::path& p) {
  try {
    io::read_point_cloud(p.string());
  } catch (const InvalidInput& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted " << p;
  return "";
}

void write_binary_ply(const fs::path& p, const std::vector<Vec3>& pts, bool with_normals_and_face) {
  std::ofstream out(p, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\ncomment scan\nelement vertex " << pts.size()
      << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (with_normals_and_face)
    out << "property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n";
  if (with_normals_and_face) out << "element face 1\nproperty list uchar int vertex_indices\n";
  out << "end_header\n";
  for (const Vec3& v : pts) {
    const float f[3] = {float(v.x()), float(v.y()), float(v.z())};
    out.write(reinterpret_cast<const char*>(f), 12);
    if (with_normals_and_face) {
      const float n[3] = {0, 0, 1};
      out.write(reinterpret_cast<const char*>(n), 12);
      out.put(char(7));
    }
  }
  if (with_normals_and_face) {
    out.put(char(4));
    const int idx[4] = {0, 1, 2, 3};
    out.write(reinterpret_cast<const char*>(idx), 16);
  }
}

TEST(ScanIo, ReadsAsciiAndBinaryPlyWithAndWithoutNormals) {
  const fs::path d = temp_dir("ply");
  write_text(
      d / "a.ply",
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n1 2 3\n4 5 6\n-7 8.5 9e1\n3 0 1 "
      "2\n");
  const auto a = io::read_point_cloud((d / "a.ply").string());
  ASSERT_EQ(a.points.size(), 3u);
  EXPECT_EQ(a.points[2], Vec3(-7, 8.5, 90));
  EXPECT_TRUE(a.normals.empty());
  ASSERT_EQ(a.faces.size(), 1u);

  const std::vector<Vec3> pts = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.5}};
  write_binary_ply(d / "b.ply", pts, true);
  const auto b = io::read_point_cloud((d / "b.ply").string());
  ASSERT_EQ(b.points.size(), 4u);
  EXPECT_EQ(b.points[3], Vec3(0, 1, 0.5));
  ASSERT_EQ(b.normals.size(), 4u);
  EXPECT_EQ(b.normals[1], Vec3(0, 0, 1));
  EXPECT_EQ(b.faces.size(), 2u);  // the quad, fan-triangulated
  write_binary_ply(d / "c.ply", pts, false);
  EXPECT_EQ(io::read_point_cloud((d / "c.ply").string()).points.size(), 4u);
  fs::remove_all(d);
}

TEST(ScanIo, ReadsObjAndStl) {
  const fs::path d = temp_dir("objstl");
  write_text(d / "m.obj",
             "# x\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\nf -4 -3 -2\n");
  const auto o = io::read_point_cloud((d / "m.obj").string());
  EXPECT_EQ(o.points.size(), 4u);
  EXPECT_EQ(o.faces.size(), 3u);
  write_text(
      d / "m.stl",
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nendloop\nendfacet\n"
      "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid "
      "t\n");
  const auto s = io::read_point_cloud((d / "m.stl").string());
  EXPECT_EQ(s.points.size(), 4u);  // shared corners merged
  EXPECT_EQ(s.faces.size(), 2u);
  fs::remove_all(d);
}

TEST(ScanIo, BadScansGiveClearErrors) {
  const fs::path d = temp_dir("bad");
  write_text(d / "empty.ply", "");
  EXPECT_EQ(expect_invalid(d / "empty.ply"), "empty.ply: the file is empty");
  write_text(d / "junk.ply", "hello\n");
  EXPECT_EQ(expect_invalid(d / "junk.ply"), "junk.ply: not a PLY file (missing 'ply' magic line)");
  write_text(d / "none.ply",
             "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n");
  EXPECT_EQ(expect_invalid(d / "none.ply"), "none.ply: the file contains no points");
  write_text(d / "nan.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n0 0 0\nnan 1 1\n1 2 -nan\n");
  EXPECT_EQ(
      expect_invalid(d / "nan.ply"),
      "nan.ply: 2 of 3 points have non-finite (NaN/Inf) coordinates (first: point 1); remove them from the "
      "scan before validating");
  write_text(d / "scan.xyz", "0 0 0\n");
  EXPECT_EQ(expect_invalid(d / "scan.xyz"),
            "scan.xyz: unsupported scan format '.xyz' (supported: .ply, .obj, .stl)");
  write_text(d / "big.ply",
             "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nend_header\n");
  EXPECT_EQ(
      expect_invalid(d / "big.ply"),
      "big.ply: unsupported PLY format 'binary_big_endian' (ascii and binary_little_endian are supported)");
  write_binary_ply(d / "cut.ply", {{0, 0, 0}, {1, 1, 1}}, false);
  fs::resize_file(d / "cut.ply", fs::file_size(d / "cut.ply") - 5);
  EXPECT_EQ(expect_invalid(d / "cut.ply"), "cut.ply: file ends inside vertex 1 of 2 (truncated PLY)");
  EXPECT_THROW(io::read_point_cloud((d / "missing.ply").string()), IoError);
  fs::remove_all(d);
}

TEST(ScanIo, DeviationPlyParsesBack) {
  const fs::path d = temp_dir("dev");
  const std::vector<Vec3> pts = {{1, 2, 3}, {-4, 5.5, 6}};
  const std::vector<io::Rgb> col = {io::Rgb{255, 0, 0}, io::Rgb{0, 0, 255}};
  io::write_deviation_ply((d / "h.ply").string(), pts, col, {0.25, -1.5}, {0, 1}, {"colour range -1 1 mm"});
  const auto back = io::read_deviation_ply((d / "h.ply").string());
  ASSERT_EQ(back.points.size(), 2u);
  EXPECT_EQ(back.points[1], Vec3(-4, 5.5, 6));
  EXPECT_EQ(back.colors[1], (io::Rgb{0, 0, 255}));
  EXPECT_EQ(back.distance[1], -1.5);
  EXPECT_EQ(back.trimmed[1], 1);
  EXPECT_EQ(back.comments.front(), "units mm");
  // The heatmap is also a readable scan.
  EXPECT_EQ(io::read_point_cloud((d / "h.ply").string()).points.size(), 2u);
  EXPECT_THROW(io::write_deviation_ply((d / "x.ply").string(), pts, col, {std::nan(""), 0}, {0, 0}),
               InvalidInput);
  EXPECT_FALSE(fs::exists(d / "x.ply"));
  fs::remove_all(d);
}

void write_obj(const fs::path& p, const core::TriangleMesh& m) {
  std::ofstream out(p);
  out << "# units mm\n";
  for (const Vec3& v : m.vertices) out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& f : m.faces) out << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << "\n";
}

int run_cli(const std::string& args) {
  const int rc = std::system((std::string(UMBRELLA_CLI) + " validate " + args + " >/dev/null 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(ValidateCli, WritesReportHeatmapAndHistogram) {
  const fs::path d = temp_dir("cli");
  const core::TriangleMesh saddle = ::umbrella::test::analytic_saddle();
  write_obj(d / "target.obj", saddle);
  ::umbrella::test::ScanRecipe rc;
  rc.inliers = 15000;
  const auto s = ::umbrella::test::make_scan(saddle, rc, 51);
  write_binary_ply(d / "scan.ply", s.points, false);
  const std::string base = (d / "scan.ply").string() + " --target " + (d / "target.obj").string();
  ASSERT_EQ(run_cli(base + " --report " + (d / "r.json").string() + " --heatmap " + (d / "h.ply").string() +
                    " --histogram " + (d / "h.svg").string()),
            0);
  const auto j = io::read_json((d / "r.json").string());
  EXPECT_EQ(j["units"], "mm");
  EXPECT_NEAR(j["registration"]["scale"].get<double>() / s.truth.scale, 1.0, 0.005);
  EXPECT_EQ(j["registration"]["rotation"].size(), 3u);
  EXPECT_EQ(j["registration"]["translation"].size(), 3u);
  for (const char* k : {"rmse", "overlap"}) EXPECT_TRUE(j["registration"].contains(k)) << k;
  for (const char* k : {"max_rel", "mean_rel", "rms_rel", "p95_rel", "bbox_diagonal"})
    EXPECT_TRUE(j["deviation"].contains(k)) << k;
  const double diag = j["deviation"]["bbox_diagonal"].get<double>();
  EXPECT_NEAR(j["deviation"]["mean_rel"].get<double>() * diag / s.mean_abs_noise, 1.0, 0.1);
  EXPECT_EQ(j["points_used"].get<std::size_t>() + j["points_trimmed"].get<std::size_t>(), s.points.size());
  const auto heat = io::read_deviation_ply((d / "h.ply").string());
  ASSERT_EQ(heat.points.size(), s.points.size());
  std::size_t flagged = 0;
  for (auto t : heat.trimmed) flagged += t;
  EXPECT_EQ(flagged, j["points_trimmed"].get<std::size_t>());
  // The signed extremes point at heatmap vertices that carry them (issue 20: where to look).
  for (const char* set : {"deviation", "deviation_all_points"})
    for (const char* which : {"max_signed", "min_signed"}) {
      const auto& dev = j[set];
      const auto k = dev[std::string(which) + "_point"].get<std::size_t>();
      ASSERT_LT(k, heat.points.size());
      EXPECT_NEAR(heat.distance[k], dev[which].get<double>(), 1e-4 * diag) << set << " " << which;
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(heat.points[k][c],
                    dev[std::string(which) + "_at"][static_cast<std::size_t>(c)].get<double>(), 1e-3)
            << set << " " << which;
    }
  EXPECT_GT(j["deviation_all_points"]["max_signed"].get<double>(), 0);
  EXPECT_LT(j["deviation_all_points"]["min_signed"].get<double>(), 0);
  std::ifstream svg(d / "h.svg");
  const std::string text((std::istreambuf_iterator<char>(svg)), {});
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_NE(text.find("units: mm"), std::string::npos);
  EXPECT_NE(text.find("</svg>"), std::string::npos);

  // Bad input: exit 2 (input) or 3 (registration), and no report is written.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> N(0, 1);
  std::vector<Vec3> blob;
  for (int i = 0; i < 5000; ++i) blob.emplace_back(N(rng), 0.5 * N(rng), 0.3 * N(rng));
  write_binary_ply(d / "blob.ply", blob, false);
  write_text(d / "empty.ply", "");
  write_text(d / "nan.ply",
             "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n0 0 0\nnan 1 1\n");
  write_text(d / "scan.xyz", "0 0 0\n");
  const std::string target =
      " --target " + (d / "target.obj").string() + " --report " + (d / "bad.json").string();
  EXPECT_EQ(run_cli((d / "blob.ply").string() + target), 3);
  EXPECT_EQ(run_cli((d / "empty.ply").string() + target), 2);
  EXPECT_EQ(run_cli((d / "nan.ply").string() + target), 2);
  EXPECT_EQ(run_cli((d / "scan.xyz").string() + target), 2);
  EXPECT_EQ(run_cli((d / "scan.ply").string() + " --report " + (d / "bad.json").string()), 2);  // no target
  EXPECT_FALSE(fs::exists(d / "bad.json"));
  fs::remove_all(d);
}

Eigen::Matrix3d rotation_of(const nlohmann::json& pose) {
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
      R(i, k) = pose["rotation"][static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
  return R;
}

TEST(ValidateCli, SymmetricSaddleIsAmbiguousUnlessSideDecides) {
  // Issue 20: a saddle z ∝ x² − y² over a disk is mapped onto itself by a 180° turn about the line
  // z = 0, x = y, which reverses its normal. A scan without a distinguishing feature fits both
  // sides equally: exit 3 with an "ambiguous" report naming both poses; --side picks one.
  const fs::path d = temp_dir("side");
  const core::TriangleMesh saddle = ::umbrella::test::symmetric_saddle();
  write_obj(d / "target.obj", saddle);
  ::umbrella::test::ScanRecipe rc;
  rc.inliers = 15000;
  const auto s = ::umbrella::test::make_scan(saddle, rc, 52);
  write_binary_ply(d / "scan.ply", s.points, false);
  const std::string base = (d / "scan.ply").string() + " --target " + (d / "target.obj").string();
  const std::string report = " --report " + (d / "r.json").string();
  ASSERT_EQ(run_cli(base + report), 3);
  const auto amb = io::read_json((d / "r.json").string());
  EXPECT_EQ(amb["status"], "ambiguous");
  EXPECT_EQ(amb["units"], "mm");
  ASSERT_EQ(amb["poses"].size(), 2u);
  EXPECT_EQ(amb["poses"][0]["side"], "keep");
  EXPECT_EQ(amb["poses"][1]["side"], "flip");
  EXPECT_NE(amb["message"].get<std::string>().find("ambiguous"), std::string::npos);
  // The two poses differ by a half turn (the symmetry), one of them is the truth up to the half
  // turn about z that keeps the saddle's orientation (an equivalent pose).
  const Eigen::Matrix3d keep = rotation_of(amb["poses"][0]), flip = rotation_of(amb["poses"][1]);
  EXPECT_NEAR(::umbrella::test::angle_between_deg(keep, flip), 180, 2);
  double nearest = 360;
  for (const Eigen::Matrix3d& R : {keep, flip})
    for (const double turn : {0.0, M_PI})
      nearest = std::min(
          nearest, ::umbrella::test::angle_between_deg(
                       R, Eigen::AngleAxisd(turn, Vec3::UnitZ()).toRotationMatrix() * s.truth.rotation));
  EXPECT_LT(nearest, 1.0);
  for (const char* side : {"keep", "flip"}) {
    ASSERT_EQ(run_cli(base + report + " --side " + side), 0) << side;
    const auto j = io::read_json((d / "r.json").string());
    EXPECT_EQ(j["status"], "ok");
    EXPECT_EQ(j["side_policy"], side);
    EXPECT_EQ(j["registration"]["side"]["decision"], side);
    EXPECT_TRUE(j["registration"]["side"]["opposite_fits"].get<bool>());
    const Eigen::Matrix3d R = rotation_of(j["registration"]);
    EXPECT_LT(::umbrella::test::angle_between_deg(R, std::string(side) == "keep" ? keep : flip), 1.0) << side;
    for (const char* k : {"max_signed", "max_signed_rel", "min_signed", "min_signed_rel"})
      EXPECT_TRUE(j["deviation"].contains(k)) << k;
    EXPECT_EQ(j["deviation"]["max_signed_at"].size(), 3u);
    EXPECT_GE(j["deviation"]["max_signed"].get<double>(), j["deviation"]["min_signed"].get<double>());
  }
  EXPECT_NE(run_cli(base + " --side sideways"), 0);
  fs::remove_all(d);
}

}  // namespace
}  // namespace umbrella
