#pragma once
// Pictures of meshes for reports: a small z-buffered software rasteriser (orthographic view,
// two-sided Lambert shading, per-vertex colour) and a PNG writer. No OpenGL, no display: the
// report must be made on a headless build machine, and the picture must be identical on every
// machine so a test can check it.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::io {

/// 8-bit RGB colour.
struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

/// An RGB image, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<Rgb> pixels;  ///< width * height, row-major
  Rgb& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * width + x]; }
  const Rgb& at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

/// The perceptually uniform "viridis" colour map at t in [0, 1] (clamped); used for every
/// deviation picture so that equal colour steps mean equal deviation steps.
Rgb viridis(double t);

/// Orthographic camera looking at the mesh's bounding box centre.
struct RenderOptions {
  int width_px = 720;  ///< output size (the mesh is fitted with a margin)
  int height_px = 480;
  double azimuth_deg = -35;   ///< rotation of the view direction about +z
  double elevation_deg = 35;  ///< angle of the view direction above the xy plane
  int supersampling = 2;      ///< n×n samples per pixel, box-filtered (anti-aliasing)
  Rgb background{255, 255, 255};
  /// Points the view is fitted to besides the mesh's own vertices: a sequence of pictures of one
  /// scene (the steps of a deployment) given the same points keeps one scale and centre.
  std::vector<core::Vec3> frame_points;
  /// Validates sizes (1..8192 px), supersampling (1..4) and finite angles.
  void validate() const;
};

/// Renders `mesh` with one colour per vertex (interpolated over each face). Throws InvalidInput
/// when the mesh is empty, a coordinate is not finite or `vertex_colors` has the wrong size.
Image render_mesh(const core::TriangleMesh& mesh, const std::vector<Rgb>& vertex_colors,
                  const RenderOptions& options);

/// Maps per-vertex scalars to viridis over [lo, hi].
std::vector<Rgb> colors_from_values(const std::vector<double>& values, double lo, double hi);

/// PNG bytes (8-bit RGB, zlib-compressed, CRC-checked chunks).
std::string encode_png(const Image& image);

/// Writes a PNG atomically.
void write_png(const std::string& path, const Image& image);

/// Base64 (RFC 4648, with padding), for data: URIs in self-contained HTML.
std::string base64(const std::string& bytes);
/// The inverse of base64(); throws InvalidInput for a character outside the alphabet or a length
/// that is not a multiple of 4.
std::string base64_decode(const std::string& text);

}  // namespace umbrella::io
