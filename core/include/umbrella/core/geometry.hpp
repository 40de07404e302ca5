#pragma once
// Small geometry types shared by every module. Conventions:
//  * lengths in millimetres unless a name says otherwise;
//  * Frame columns are (tangent/bisector b, n x b, n): right-handed, orthonormal;
//  * Rotation is an orthonormal 3x3 matrix acting on column vectors.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

namespace umbrella::core {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// A rotation; stored as an orthonormal matrix (no quaternion sign ambiguity in files).
struct Rotation {
  Mat3 matrix = Mat3::Identity();
  Vec3 operator*(const Vec3& v) const { return matrix * v; }
  Rotation operator*(const Rotation& o) const { return {matrix * o.matrix}; }
  /// Rodrigues' formula for the axis-angle vector w (angle |w|, radians).
  static Rotation from_axis_angle(const Vec3& w) {
    const double a = w.norm();
    if (a == 0.0) return {};
    return {Eigen::AngleAxisd(a, w / a).toRotationMatrix()};
  }
};

/// An orthonormal frame [b, n x b, n] built from a bisector b and an axis n (n must be ⟂ b).
struct Frame {
  Vec3 b = Vec3::UnitX();
  Vec3 n = Vec3::UnitZ();
  Mat3 matrix() const {
    Mat3 F;
    F.col(0) = b;
    F.col(1) = n.cross(b);
    F.col(2) = n;
    return F;
  }
};

/// An indexed triangle mesh; `units` says what one coordinate unit is ("mm" for user data).
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> faces;
  bool empty() const { return vertices.empty() || faces.empty(); }
};

/// Axis-aligned box of points; diagonal() is the length scale of every *_rel figure.
struct BoundingBox {
  Vec3 lo = Vec3::Constant(1e300);
  Vec3 hi = Vec3::Constant(-1e300);
  void extend(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  double diagonal() const { return hi.x() >= lo.x() ? (hi - lo).norm() : 0.0; }
};

template <typename Points>
BoundingBox bounding_box(const Points& pts) {
  BoundingBox b;
  for (const auto& p : pts) b.extend(p);
  return b;
}

/// True when every coordinate is finite.
inline bool all_finite(const Vec3& v) {
  return v.allFinite();
}

}  // namespace umbrella::core
