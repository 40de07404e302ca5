#include "umbrella/io/mesh_io.hpp"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <memory>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"

namespace umbrella::io {
namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool is_gltf(const std::string& ext) {
  return ext == ".gltf" || ext == ".glb";
}

// Applies the node transforms on the way down (like aiProcess_PreTransformVertices, but without
// that step's merging of materials, which we do not need).
void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, double scale,
             core::TriangleMesh& out, std::map<std::array<double, 3>, int>& index_of) {
  const aiMatrix4x4 T = parent * node->mTransformation;
  for (unsigned k = 0; k < node->mNumMeshes; ++k) {
    const aiMesh* m = scene->mMeshes[node->mMeshes[k]];
    std::vector<int> local(m->mNumVertices);
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D p = T * m->mVertices[v];
      const std::array<double, 3> key{scale * p.x, scale * p.y, scale * p.z};
      // Merge vertices at identical positions across meshes and face corners.
      auto [it, inserted] = index_of.emplace(key, static_cast<int>(out.vertices.size()));
      if (inserted) out.vertices.emplace_back(key[0], key[1], key[2]);
      local[v] = it->second;
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      out.faces.push_back({local[face.mIndices[0]], local[face.mIndices[1]], local[face.mIndices[2]]});
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    collect(scene, node->mChildren[c], T, scale, out, index_of);
}

void check_writable(const core::TriangleMesh& mesh, const std::optional<VertexColors>& colors,
                    const std::string& path) {
  UMBRELLA_REQUIRE(!mesh.vertices.empty() && !mesh.faces.empty(), path, ": refusing to write an empty mesh");
  const int nv = static_cast<int>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    UMBRELLA_REQUIRE(mesh.vertices[i].allFinite(), path, ": vertex ", i, " has a non-finite coordinate");
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int v : mesh.faces[f])
      UMBRELLA_REQUIRE(v >= 0 && v < nv, path, ": face ", f, " names vertex ", v, " of ", nv);
  if (colors)
    UMBRELLA_REQUIRE(colors->size() == mesh.vertices.size(), path, ": ", colors->size(), " colours for ", nv,
                     " vertices");
}

int to_byte(double c) {
  return static_cast<int>(std::lround(255.0 * std::clamp(c, 0.0, 1.0)));
}

void write_ply(std::ostream& os, const core::TriangleMesh& mesh, const std::optional<VertexColors>& colors) {
  os << "ply\nformat ascii 1.0\ncomment units mm\ncomment written by umbrella-fab\n";
  os << "element vertex " << mesh.vertices.size()
     << "\nproperty double x\nproperty double y\nproperty double z\n";
  if (colors) os << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  os << "element face " << mesh.faces.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  os << std::setprecision(12);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& p = mesh.vertices[i];
    os << p.x() << ' ' << p.y() << ' ' << p.z();
    if (colors)
      os << ' ' << to_byte((*colors)[i][0]) << ' ' << to_byte((*colors)[i][1]) << ' '
         << to_byte((*colors)[i][2]);
    os << '\n';
  }
  for (const auto& f : mesh.faces) os << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
}

void write_obj(std::ostream& os, const core::TriangleMesh& mesh, const std::optional<VertexColors>& colors) {
  os << "# units: mm\n# written by umbrella-fab\n" << std::setprecision(12);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& p = mesh.vertices[i];
    os << "v " << p.x() << ' ' << p.y() << ' ' << p.z();
    // "v x y z r g b" is the common vertex-colour extension of OBJ (MeshLab, assimp, Blender).
    if (colors) os << ' ' << (*colors)[i][0] << ' ' << (*colors)[i][1] << ' ' << (*colors)[i][2];
    os << '\n';
  }
  for (const auto& f : mesh.faces) os << "f " << f[0] + 1 << ' ' << f[1] + 1 << ' ' << f[2] + 1 << '\n';
}

void write_gltf(const std::string& tmp, const std::string& ext, const core::TriangleMesh& mesh,
                const std::optional<VertexColors>& colors) {
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode("umbrella-fab (units: m)");
  scene->mRootNode->mNumMeshes = 1;
  scene->mRootNode->mMeshes = new unsigned[1]{0};
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial* [1] { new aiMaterial() };
  scene->mNumMeshes = 1;
  auto* m = new aiMesh();
  scene->mMeshes = new aiMesh* [1] { m };
  m->mMaterialIndex = 0;
  m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  m->mNumVertices = static_cast<unsigned>(mesh.vertices.size());
  m->mVertices = new aiVector3D[m->mNumVertices];
  for (unsigned i = 0; i < m->mNumVertices; ++i) {
    const core::Vec3 p = 1e-3 * mesh.vertices[i];  // glTF is metres by specification
    m->mVertices[i] =
        aiVector3D(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  }
  if (colors) {
    m->mColors[0] = new aiColor4D[m->mNumVertices];
    for (unsigned i = 0; i < m->mNumVertices; ++i)
      m->mColors[0][i] = aiColor4D(static_cast<float>((*colors)[i][0]), static_cast<float>((*colors)[i][1]),
                                   static_cast<float>((*colors)[i][2]), 1.0f);
  }
  m->mNumFaces = static_cast<unsigned>(mesh.faces.size());
  m->mFaces = new aiFace[m->mNumFaces];
  for (unsigned f = 0; f < m->mNumFaces; ++f) {
    m->mFaces[f].mNumIndices = 3;
    m->mFaces[f].mIndices = new unsigned[3];
    for (int k = 0; k < 3; ++k) m->mFaces[f].mIndices[k] = static_cast<unsigned>(mesh.faces[f][k]);
  }
  Assimp::Exporter exporter;
  const char* format = ext == ".glb" ? "glb2" : "gltf2";
  if (exporter.Export(scene.get(), format, tmp) != AI_SUCCESS)
    throw IoError(str_cat("cannot write ", tmp, ": ", exporter.GetErrorString()));
}

}  // namespace

double units_to_mm(const std::string& unit) {
  if (unit == "mm") return 1.0;
  if (unit == "cm") return 10.0;
  if (unit == "m") return 1000.0;
  if (unit == "in") return 25.4;
  throw InvalidInput(str_cat("unknown length unit \"", unit, "\" (expected mm, cm, m or in)"));
}

core::TriangleMesh read_triangle_mesh(const std::string& path, double units_to_mm) {
  if (!std::filesystem::exists(path)) throw IoError(str_cat(path, ": no such file"));
  const std::string ext = lower_extension(path);
  const double scale = units_to_mm == kAutoUnits ? (is_gltf(ext) ? 1000.0 : 1.0) : units_to_mm;
  UMBRELLA_REQUIRE(std::isfinite(scale) && scale > 0, path, ": units_to_mm must be > 0, got ", units_to_mm);
  Assimp::Importer importer;
  // Positions are all we need; dropping normals/uvs lets corners at one position merge.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                              aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS | aiComponent_COLORS |
                                  aiComponent_TEXCOORDS | aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
                                  aiComponent_TEXTURES | aiComponent_LIGHTS | aiComponent_CAMERAS |
                                  aiComponent_MATERIALS);
  const aiScene* scene = importer.ReadFile(path, aiProcess_RemoveComponent | aiProcess_Triangulate |
                                                     aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr)
    throw IoError(str_cat(path, ": cannot read mesh (", importer.GetErrorString(), ")"));
  core::TriangleMesh out;
  std::map<std::array<double, 3>, int> index_of;
  collect(scene, scene->mRootNode, aiMatrix4x4(), scale, out, index_of);
  UMBRELLA_REQUIRE(!out.faces.empty(), path, ": the file holds no triangles");
  return out;
}

void write_triangle_mesh(const std::string& path, const core::TriangleMesh& mesh,
                         const std::optional<VertexColors>& colors) {
  const std::string ext = lower_extension(path);
  UMBRELLA_REQUIRE(ext == ".ply" || ext == ".obj" || is_gltf(ext), path, ": unsupported mesh extension \"",
                   ext, "\" (expected .ply, .obj, .gltf or .glb)");
  check_writable(mesh, colors, path);
  if (ext == ".ply") {
    core::write_file_atomically(path, [&](std::ostream& os) { write_ply(os, mesh, colors); });
  } else if (ext == ".obj") {
    core::write_file_atomically(path, [&](std::ostream& os) { write_obj(os, mesh, colors); });
  } else {
    core::write_path_atomically(path, [&](const std::string& tmp) { write_gltf(tmp, ext, mesh, colors); });
  }
}

}  // namespace umbrella::io
