#pragma once
// 3MF (3D Manufacturing Format) through lib3mf 1.8 (Debian's lib3mf-dev); lib3mf stays private.
// Unlike STL, 3MF carries its unit: we always set millimetre explicitly. Each object is one named
// mesh with one build item (identity transform). lib3mf stores vertices as 32-bit floats and
// writes 6 decimals, so coordinates round-trip to float precision (as STL does).
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::io {

struct NamedMesh {
  std::string name;  ///< object name ("U012/plate-top", or the design name for a one-piece print)
  core::TriangleMesh mesh;
};

/// Writes one 3MF object per entry, unit millimetre, atomically. Throws InvalidInput for an empty
/// list, an empty mesh or a vertex index out of range (naming the object), IoError when lib3mf
/// fails (with its message).
void write_3mf(const std::string& path, const std::vector<NamedMesh>& objects);

struct ThreeMfModel {
  std::string unit;                ///< "micron", "millimeter", "centimeter", "inch", "foot", "meter"
  std::vector<NamedMesh> objects;  ///< mesh objects in file order
  int build_items = 0;
};
/// Reads a 3MF file with lib3mf's reader. Throws IoError naming the file on failure.
ThreeMfModel read_3mf(const std::string& path);

}  // namespace umbrella::io
