#pragma once
// Reading scans (point clouds or meshes) and writing per-point deviation maps.
//
// Scans of several million points must load in seconds, so PLY (ASCII and binary little-endian,
// the formats photogrammetry tools export) is parsed by our own reader: only the vertex
// positions x,y,z (and nx,ny,nz when present) and, when a face element is present, its vertex
// index lists. OBJ (v/vn/f) and STL (ASCII and binary; identical corners merged) are read by small
// own readers too. Lengths are whatever unit the scan was made in; callers scale it.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::io {

/// Points of a scan, optional per-point normals (empty or one per point) and optional triangles
/// (empty for a pure point cloud; polygons are fan-triangulated).
struct PointCloud {
  std::vector<core::Vec3> points;
  std::vector<core::Vec3> normals;
  std::vector<std::array<int, 3>> faces;
};

/// Reads a .ply, .obj or .stl file (format chosen by extension, case-insensitive).
/// Throws InvalidInput naming the file for: unsupported extension, malformed header/content,
/// a file without points, and points with non-finite coordinates (the message gives their count
/// and the first index: NaN points are never dropped silently). Throws IoError when unreadable.
PointCloud read_point_cloud(const std::string& path);

/// The same file as a triangle mesh; throws InvalidInput when it holds no triangles.
core::TriangleMesh read_point_cloud_as_mesh(const std::string& path);

/// RGB colour of one point.
using Rgb = std::array<std::uint8_t, 3>;

/// Writes a binary little-endian PLY, atomically: per vertex float x,y,z (mm), uchar
/// red,green,blue, float `distance` (signed deviation, mm) and uchar `trimmed` (1 when the point
/// was counted as an outlier). `comments` become `comment` header lines (units are always stated).
/// All arrays must have the same length; non-finite values are refused (InvalidInput).
void write_deviation_ply(const std::string& path, const std::vector<core::Vec3>& points,
                         const std::vector<Rgb>& colors, const std::vector<double>& distance,
                         const std::vector<std::uint8_t>& trimmed,
                         const std::vector<std::string>& comments = {});

/// Parse-back of write_deviation_ply (for tests and tools): points, colours, distances, flags.
struct DeviationPly {
  std::vector<core::Vec3> points;
  std::vector<Rgb> colors;
  std::vector<double> distance;
  std::vector<std::uint8_t> trimmed;
  std::vector<std::string> comments;
};
DeviationPly read_deviation_ply(const std::string& path);

}  // namespace umbrella::io
