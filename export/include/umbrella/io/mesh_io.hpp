#pragma once
// Triangle-mesh files in and out (targets, scans, previews). Reading goes through assimp (OBJ, PLY,
// STL, OFF, glTF/GLB and everything else assimp reads); writing is by extension: .ply and .obj are
// written by us (ASCII, with a units comment), .gltf/.glb through assimp. Every write is atomic.
//
// Units: our meshes are millimetres. glTF is metres by its specification, so .gltf/.glb files are
// written in metres and read as metres by default (units_to_mm = kAutoUnits).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::io {

/// `units_to_mm` value meaning "from the format": 1000 for glTF/GLB (metres), 1 otherwise.
constexpr double kAutoUnits = 0.0;

/// Reads every triangle of every mesh in the file (polygons are triangulated, points and lines are
/// ignored, node transforms are applied) and multiplies coordinates by `units_to_mm`. Vertices at
/// identical positions are merged (OBJ/STL store one copy per face corner).
/// Throws IoError (missing/unreadable file) or InvalidInput (no triangles, bad units).
core::TriangleMesh read_triangle_mesh(const std::string& path, double units_to_mm = kAutoUnits);

/// Per-vertex RGB colours, components in [0, 1].
using VertexColors = std::vector<std::array<double, 3>>;

/// Writes `mesh` (mm) to .ply, .obj, .gltf or .glb, chosen by the extension, atomically.
/// `colors`, when given, must have one entry per vertex. Throws InvalidInput (extension, sizes,
/// non-finite coordinates) or IoError.
void write_triangle_mesh(const std::string& path, const core::TriangleMesh& mesh,
                         const std::optional<VertexColors>& colors = std::nullopt);

/// Length units accepted on the command line: "mm", "cm", "m", "in" -> factor to millimetres.
/// Throws InvalidInput naming the accepted units.
double units_to_mm(const std::string& unit);

}  // namespace umbrella::io
