#pragma once
// Conformal flattening of the target with a free boundary (paper §5.1: the map f⁻¹ : S -> R²),
// and the piecewise-linear lift f back onto S used to sample the coarse grid.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::design {

enum class FlattenMethod {
  /// Least-squares conformal map (Lévy et al. 2002; CGAL LSCM_parameterizer_3), two boundary
  /// vertices pinned, boundary otherwise free. Not guaranteed injective: flips are counted.
  Lscm,
  /// Boundary First Flattening (Sawhney & Crane 2017), automatic mode with zero boundary scale:
  /// the conformal map of least area distortion; interior by harmonic extension.
  Bff,
};
const char* to_string(FlattenMethod m);
FlattenMethod flatten_method_from_string(const std::string& s);  // throws InvalidInput

struct FlattenOptions {
  /// Default BFF (least area distortion; it reproduces the authors' dome scale factors best);
  /// LSCM is the fallback.
  FlattenMethod method = FlattenMethod::Bff;
  /// Flipped (inverted) flat triangles allowed before flattening fails; default 0.
  int max_flipped_triangles = 0;
  void validate() const;
};

/// Distortion statistics of the flat map (per face, from the 2×2 Jacobian of flat -> surface with
/// singular values s1 >= s2). Quasi-conformal distortion is s1/s2 (1 = conformal); the log scale
/// factor is u = log sqrt(s1 s2) = ½ log(area_surface / area_flat).
struct FlattenReport {
  std::string method;
  int flipped_triangles = 0;
  double qc_max = 1, qc_mean = 1;  ///< area-weighted mean
  double log_scale_min = 0, log_scale_max = 0;
  double area_distortion_ratio = 1;  ///< max/min of the face area ratio (= exp(2 (u_max - u_min)))
};

/// The flattened surface. `uv` is normalised by a similarity (centroid at 0, flat area = surface
/// area, so flat lengths are "mm on average"); the free-boundary map leaves that similarity open.
struct Flattening {
  core::TriangleMesh surface;            ///< the (checked) target, mm
  std::vector<core::Vec2> uv;            ///< per surface vertex, normalised flat coordinates
  std::vector<double> vertex_log_scale;  ///< u_i: area-weighted mean of the incident faces' u
  std::vector<double> face_log_scale;    ///< u_f = ½ log(A_surface / A_flat)
  std::vector<int> boundary;             ///< boundary loop (vertex indices, counter-clockwise in uv)
  FlattenReport report;
};

/// Flattens a disk-like surface (run prepare_target first). Throws GeometryError when the
/// parameterizer fails or produces more flipped triangles than allowed.
Flattening flatten_conformal(const core::TriangleMesh& surface, const FlattenOptions& options = {});

/// Point location in the flat mesh and the lift f : flat -> surface (barycentric interpolation).
class FlatMap {
 public:
  explicit FlatMap(const Flattening& flat);
  ~FlatMap();
  FlatMap(FlatMap&&) noexcept;
  FlatMap& operator=(FlatMap&&) noexcept;

  /// True when p lies in a flat triangle (up to a relative tolerance of 1e-9 of the flat size).
  bool contains(const core::Vec2& p) const;
  /// f(p): surface point at flat point p. Outside the flat domain the affine map of the nearest
  /// flat triangle is extrapolated (a point near the surface, beyond its boundary).
  core::Vec3 lift(const core::Vec2& p) const;
  /// Signed distance-free test data for plots: boundary polygon in flat coordinates.
  const std::vector<core::Vec2>& boundary_polygon() const;
  /// Flat bounding box (lo, hi).
  std::pair<core::Vec2, core::Vec2> bounds() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace umbrella::design
