// Meshing of solids, closed-mesh checks and binary STL (little-endian, 50 bytes per facet).
#include "umbrella/io/stl_io.hpp"

#include <BRepMesh_IncrementalMesh.hxx>
#include <BRep_Tool.hxx>
#include <Poly_Triangulation.hxx>
#include <Standard_Failure.hxx>
#include <TopExp_Explorer.hxx>
#include <TopLoc_Location.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <unordered_map>

#include "step_solid_impl.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"

namespace umbrella::io {

void MeshOptions::validate() const {
  UMBRELLA_REQUIRE(std::isfinite(linear_deflection_mm) && linear_deflection_mm > 0,
                   "linear_deflection_mm: must be > 0 (got ", linear_deflection_mm, ")");
  UMBRELLA_REQUIRE(
      std::isfinite(angular_deflection_rad) && angular_deflection_rad > 0 && angular_deflection_rad < 3.2,
      "angular_deflection_rad: must be in (0, pi] (got ", angular_deflection_rad, ")");
}

namespace {
// Nodes of adjacent faces on a shared edge come from the same edge discretisation; merging on a
// 1 nm grid joins them without joining distinct vertices of a mm-scale part.
struct GridKey {
  long long x, y, z;
  bool operator<(const GridKey& o) const {
    if (x != o.x) return x < o.x;
    if (y != o.y) return y < o.y;
    return z < o.z;
  }
};
GridKey grid_key(const core::Vec3& p) {
  return {std::llround(p.x() * 1e6), std::llround(p.y() * 1e6), std::llround(p.z() * 1e6)};
}
}  // namespace

core::TriangleMesh triangulate(const Solid& solid, const MeshOptions& options, const std::string& what) {
  options.validate();
  core::TriangleMesh mesh;
  try {
    const TopoDS_Shape& shape = solid.impl().shape;
    BRepMesh_IncrementalMesh mesher(shape, options.linear_deflection_mm, Standard_False,
                                    options.angular_deflection_rad, Standard_False);
    UMBRELLA_REQUIRE_AS(GeometryError, mesher.IsDone(), what, ": meshing failed");
    std::map<GridKey, int> index;
    for (TopExp_Explorer ex(shape, TopAbs_FACE); ex.More(); ex.Next()) {
      const TopoDS_Face& face = TopoDS::Face(ex.Current());
      TopLoc_Location loc;
      const Handle(Poly_Triangulation) tri = BRep_Tool::Triangulation(face, loc);
      UMBRELLA_REQUIRE_AS(GeometryError, !tri.IsNull(), what, ": a face has no triangulation");
      const gp_Trsf tr = loc.Transformation();
      std::vector<int> local(tri->NbNodes() + 1, -1);
      for (Standard_Integer i = 1; i <= tri->NbNodes(); ++i) {
        const gp_Pnt p = tri->Node(i).Transformed(tr);
        const core::Vec3 v(p.X(), p.Y(), p.Z());
        auto [it, inserted] = index.emplace(grid_key(v), static_cast<int>(mesh.vertices.size()));
        if (inserted) mesh.vertices.push_back(v);
        local[i] = it->second;
      }
      const bool reversed = face.Orientation() == TopAbs_REVERSED;
      for (Standard_Integer t = 1; t <= tri->NbTriangles(); ++t) {
        Standard_Integer a, b, c;
        tri->Triangle(t).Get(a, b, c);
        if (reversed) std::swap(b, c);
        mesh.faces.push_back({local[a], local[b], local[c]});
      }
    }
  } catch (const Standard_Failure& e) {
    throw GeometryError(str_cat(what, ": OpenCASCADE meshing: ", e.GetMessageString()));
  }
  return mesh;
}

MeshCheck check_mesh(const core::TriangleMesh& mesh) {
  MeshCheck c;
  c.triangles = static_cast<int>(mesh.faces.size());
  // directed edge (a, b) -> number of uses
  std::map<std::pair<int, int>, int> directed;
  double vol6 = 0;
  for (const auto& f : mesh.faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) {
      ++c.degenerate_triangles;
      continue;
    }
    for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
    const auto& a = mesh.vertices[f[0]];
    const auto& b = mesh.vertices[f[1]];
    const auto& d = mesh.vertices[f[2]];
    vol6 += a.dot(b.cross(d));
  }
  c.volume_mm3 = vol6 / 6.0;
  for (const auto& [e, n] : directed) {
    if (e.first > e.second && directed.count({e.second, e.first})) continue;  // counted from the other side
    const auto rev = directed.find({e.second, e.first});
    const int m = rev == directed.end() ? 0 : rev->second;
    const int uses = n + m;
    if (uses == 1)
      ++c.boundary_edges;
    else if (uses > 2)
      ++c.non_manifold_edges;
    else if (n == 2 || m == 2)
      ++c.misoriented_edges;
  }
  return c;
}

void append_mesh(core::TriangleMesh& a, const core::TriangleMesh& b) {
  const int off = static_cast<int>(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const auto& f : b.faces) a.faces.push_back({f[0] + off, f[1] + off, f[2] + off});
}

namespace {
void put_f32(std::ostream& os, double v) {
  const float f = static_cast<float>(v);
  char buf[4];
  std::memcpy(buf, &f, 4);
  os.write(buf, 4);
}
}  // namespace

void write_stl_binary(const std::string& path, const core::TriangleMesh& mesh, const std::string& name) {
  UMBRELLA_REQUIRE(!mesh.faces.empty(), "STL ", path, ": mesh has no triangles");
  core::write_file_atomically(path, [&](std::ostream& os) {
    std::string header = "umbrella-fab STL units=mm " + name;
    header.resize(80, ' ');
    os.write(header.data(), 80);
    const auto n = static_cast<std::uint32_t>(mesh.faces.size());
    char cnt[4];
    std::memcpy(cnt, &n, 4);
    os.write(cnt, 4);
    for (const auto& f : mesh.faces) {
      const auto& a = mesh.vertices[f[0]];
      const auto& b = mesh.vertices[f[1]];
      const auto& c = mesh.vertices[f[2]];
      core::Vec3 nrm = (b - a).cross(c - a);
      if (nrm.norm() > 0) nrm.normalize();
      for (int k = 0; k < 3; ++k) put_f32(os, nrm[k]);
      for (const auto* v : {&a, &b, &c})
        for (int k = 0; k < 3; ++k) put_f32(os, (*v)[k]);
      const char attr[2] = {0, 0};
      os.write(attr, 2);
    }
  });
}

core::TriangleMesh read_stl_binary(const std::string& path, std::string* header) {
  std::ifstream in(path, std::ios::binary);
  UMBRELLA_REQUIRE_AS(IoError, in.good(), "cannot open STL file ", path);
  char head[80];
  std::uint32_t n = 0;
  in.read(head, 80);
  in.read(reinterpret_cast<char*>(&n), 4);
  UMBRELLA_REQUIRE_AS(IoError, in.good(), "STL ", path, ": truncated header");
  if (header) *header = std::string(head, 80);
  core::TriangleMesh mesh;
  std::map<std::array<float, 3>, int> index;
  for (std::uint32_t t = 0; t < n; ++t) {
    char rec[50];
    in.read(rec, 50);
    UMBRELLA_REQUIRE_AS(IoError, in.good(), "STL ", path, ": truncated at facet ", t, " of ", n);
    std::array<int, 3> f{};
    for (int k = 0; k < 3; ++k) {
      std::array<float, 3> v{};
      std::memcpy(v.data(), rec + 12 + 12 * k, 12);
      auto [it, inserted] = index.emplace(v, static_cast<int>(mesh.vertices.size()));
      if (inserted) mesh.vertices.emplace_back(v[0], v[1], v[2]);
      f[k] = it->second;
    }
    mesh.faces.push_back(f);
  }
  return mesh;
}

}  // namespace umbrella::io
