// Mesh files: every format we write reads back; assimp formats we only read (STL, OFF) parse with
// units; errors name the file.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/design/sample_surfaces.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::io {
namespace {
namespace fs = std::filesystem;

// One folder for the whole test program, removed when it exits (it used to be left behind).
std::string tmp(const std::string& name) {
  static const test::TempDir dir;
  return dir.file(name);
}

double max_vertex_error(const core::TriangleMesh& a, const core::TriangleMesh& b) {
  // Readers may renumber vertices; compare faces' corner positions as sets of triangles.
  EXPECT_EQ(a.faces.size(), b.faces.size());
  double worst = 0;
  for (std::size_t f = 0; f < std::min(a.faces.size(), b.faces.size()); ++f)
    for (int k = 0; k < 3; ++k)
      worst = std::max(worst, (a.vertices[a.faces[f][k]] - b.vertices[b.faces[f][k]]).norm());
  return worst;
}

class MeshRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(MeshRoundTrip, WritesAndReadsBack) {
  const core::TriangleMesh m = design::spherical_cap(300.0, 0.5, 6);
  const std::string path = tmp("cap" + GetParam());
  VertexColors colors(m.vertices.size(), {0.2, 0.4, 0.6});
  write_triangle_mesh(path, m, colors);
  const core::TriangleMesh r = read_triangle_mesh(path);
  EXPECT_EQ(r.vertices.size(), m.vertices.size());
  // assimp reads single-precision floats (1e-6 relative); glTF also stores floats, in metres.
  const double tol = GetParam() == ".glb" || GetParam() == ".gltf" ? 1e-3 : 1e-4;
  EXPECT_LT(max_vertex_error(m, r), tol);
}

INSTANTIATE_TEST_SUITE_P(Formats, MeshRoundTrip, ::testing::Values(".ply", ".obj", ".glb", ".gltf"));

TEST(MeshIo, PlyAndObjStateUnits) {
  const core::TriangleMesh m = design::saddle(100.0, 10.0, 2);
  for (const char* ext : {".ply", ".obj"}) {
    write_triangle_mesh(tmp(std::string("u") + ext), m);
    std::ifstream in(tmp(std::string("u") + ext));
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(text.find(ext == std::string(".ply") ? "comment units mm" : "# units: mm"), std::string::npos);
  }
}

TEST(MeshIo, ReadsStlAndOffWithUnits) {
  const std::string stl = tmp("two.stl");
  {
    std::ofstream o(stl);
    o << "solid t\n";
    for (const char* f : {"0 0 0  1 0 0  0 1 0", "1 0 0  1 1 0  0 1 0"}) {
      double v[9];
      std::istringstream is(f);
      for (double& x : v) is >> x;
      o << "facet normal 0 0 1\nouter loop\n";
      for (int k = 0; k < 3; ++k)
        o << "vertex " << v[3 * k] << ' ' << v[3 * k + 1] << ' ' << v[3 * k + 2] << '\n';
      o << "endloop\nendfacet\n";
    }
    o << "endsolid t\n";
  }
  const core::TriangleMesh s = read_triangle_mesh(stl, units_to_mm("in"));
  EXPECT_EQ(s.faces.size(), 2u);
  EXPECT_EQ(s.vertices.size(), 4u) << "the corners STL stores per face must be merged";
  double maxc = 0;
  for (const auto& v : s.vertices) maxc = std::max(maxc, v.maxCoeff());
  EXPECT_NEAR(maxc, 25.4, 1e-9);

  const std::string off = tmp("t.off");
  {
    std::ofstream o(off);
    o << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  }
  const core::TriangleMesh t = read_triangle_mesh(off, units_to_mm("cm"));
  ASSERT_EQ(t.faces.size(), 1u);
  EXPECT_NEAR(t.vertices[t.faces[0][1]].x() + t.vertices[t.faces[0][2]].x(), 10.0, 1e-9);
}

TEST(MeshIo, ErrorsNameTheProblem) {
  const core::TriangleMesh m = design::saddle(100.0, 10.0, 2);
  try {
    write_triangle_mesh(tmp("x.stp"), m);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(std::string(e.what()),
              tmp("x.stp") + ": unsupported mesh extension \".stp\" (expected .ply, .obj, .gltf or .glb)");
  }
  EXPECT_THROW(read_triangle_mesh(tmp("missing.obj")), IoError);
  try {
    units_to_mm("ft");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(), "unknown length unit \"ft\" (expected mm, cm, m or in)");
  }
  EXPECT_THROW(write_triangle_mesh(tmp("c.ply"), m, VertexColors(3)), InvalidInput);
  EXPECT_FALSE(fs::exists(tmp("c.ply"))) << "a refused write must leave no file";
}

}  // namespace
}  // namespace umbrella::io
