#include "umbrella/design/flatten.hpp"

#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_parameterization/LSCM_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/parameterize.h>

#include <Eigen/SVD>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>

#include "umbrella/core/error.hpp"
#include "umbrella/design/target_surface.hpp"

namespace umbrella::design {
using core::Vec2;
using core::Vec3;

namespace {
using K = CGAL::Simple_cartesian<double>;
using SurfaceMesh = CGAL::Surface_mesh<K::Point_3>;
namespace SMP = CGAL::Surface_mesh_parameterization;

double signed_area(const Vec2& a, const Vec2& b, const Vec2& c) {
  return 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
}

std::vector<Vec2> lscm_uv(const core::TriangleMesh& m) {
  SurfaceMesh sm;
  for (const auto& p : m.vertices) sm.add_vertex(K::Point_3(p.x(), p.y(), p.z()));
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const auto& t = m.faces[f];
    const auto fd = sm.add_face(SurfaceMesh::Vertex_index(t[0]), SurfaceMesh::Vertex_index(t[1]),
                                SurfaceMesh::Vertex_index(t[2]));
    if (fd == SurfaceMesh::null_face())
      throw GeometryError(str_cat("flattening: face ", f, " cannot be added to a manifold mesh"));
  }
  const auto border = CGAL::Polygon_mesh_processing::longest_border(sm).first;
  auto uvmap = sm.add_property_map<SurfaceMesh::Vertex_index, K::Point_2>("v:uv").first;
  const SMP::Error_code err = SMP::parameterize(sm, SMP::LSCM_parameterizer_3<SurfaceMesh>(), border, uvmap);
  if (err != SMP::OK) throw GeometryError(str_cat("flattening (LSCM) failed: ", SMP::get_error_message(err)));
  std::vector<Vec2> uv(m.vertices.size());
  for (std::size_t i = 0; i < uv.size(); ++i) {
    const auto& q = uvmap[SurfaceMesh::Vertex_index(static_cast<unsigned>(i))];
    uv[i] = Vec2(q.x(), q.y());
  }
  return uv;
}

// ---------------------------------------------------------------------------------------------
// Boundary First Flattening, automatic mode with u = 0 on the boundary (Sawhney & Crane 2017,
// §4: the conformal flattening of least area distortion). Notation: A = cotan Laplacian (positive
// semidefinite), K = interior angle defects, k = boundary geodesic curvatures (π − angle sum),
// u = log(flat length / surface length).
//  1. Interior scale: the flat metric has K̃ = 0, so A_II u_I = −K_I − A_IB u_B (u_B = 0).
//  2. Boundary curvature of the flat map: k̃_B = k_B + (A u)_B (sums to 2π by Gauss–Bonnet).
//  3. Boundary curve: edge lengths l̃ = e^{(u_i+u_j)/2} l, turning by k̃; the lengths are corrected
//     minimally in the l⁻¹-weighted norm so that the curve closes (BFF eq. 14).
//  4. Interior: harmonic extension of both coordinates with the curve as Dirichlet data (BFF §4.3
//     mentions this simple extension; it is conformal up to discretisation error).

struct Cotan {
  Eigen::SparseMatrix<double> A;
  std::vector<double> angle_sum;
};

Cotan cotan_laplacian(const core::TriangleMesh& m) {
  const int n = static_cast<int>(m.vertices.size());
  std::vector<Eigen::Triplet<double>> t;
  Cotan c;
  c.angle_sum.assign(n, 0.0);
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const int i = f[k], j = f[(k + 1) % 3], o = f[(k + 2) % 3];
      const Vec3 a = m.vertices[i] - m.vertices[o], b = m.vertices[j] - m.vertices[o];
      const double cot = a.dot(b) / a.cross(b).norm();
      const double w = 0.5 * cot;
      t.emplace_back(i, j, -w);
      t.emplace_back(j, i, -w);
      t.emplace_back(i, i, w);
      t.emplace_back(j, j, w);
      c.angle_sum[o] += std::atan2(a.cross(b).norm(), a.dot(b));
    }
  c.A.resize(n, n);
  c.A.setFromTriplets(t.begin(), t.end());
  return c;
}

std::vector<Vec2> bff_uv(const core::TriangleMesh& m, const std::vector<int>& boundary) {
  const int n = static_cast<int>(m.vertices.size());
  const Cotan c = cotan_laplacian(m);
  std::vector<int> local(n, -1);  // index within the interior or the boundary block
  std::vector<bool> on_boundary(n, false);
  for (std::size_t b = 0; b < boundary.size(); ++b) {
    on_boundary[boundary[b]] = true;
    local[boundary[b]] = static_cast<int>(b);
  }
  int ni = 0;
  for (int v = 0; v < n; ++v)
    if (!on_boundary[v]) local[v] = ni++;
  const int nb = static_cast<int>(boundary.size());
  if (ni == 0) throw GeometryError("flattening (BFF) needs at least one interior vertex");
  std::vector<Eigen::Triplet<double>> tii, tbi;
  for (int k = 0; k < c.A.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(c.A, k); it; ++it) {
      const int r = static_cast<int>(it.row()), col = static_cast<int>(it.col());
      if (!on_boundary[r] && !on_boundary[col]) tii.emplace_back(local[r], local[col], it.value());
      if (on_boundary[r] && !on_boundary[col]) tbi.emplace_back(local[r], local[col], it.value());
    }
  Eigen::SparseMatrix<double> Aii(ni, ni), Abi(nb, ni);
  Aii.setFromTriplets(tii.begin(), tii.end());
  Abi.setFromTriplets(tbi.begin(), tbi.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(Aii);
  if (solver.info() != Eigen::Success)
    throw GeometryError("flattening (BFF): the cotan Laplacian is not positive definite");

  // 1. Interior log scale factors.
  Eigen::VectorXd K(ni);
  for (int v = 0; v < n; ++v)
    if (!on_boundary[v]) K[local[v]] = 2 * M_PI - c.angle_sum[v];
  const Eigen::VectorXd uI = solver.solve(-K);
  // 2. Target boundary curvature.
  const Eigen::VectorXd Au_b = Abi * uI;
  std::vector<double> kt(nb);
  for (int b = 0; b < nb; ++b) kt[b] = (M_PI - c.angle_sum[boundary[b]]) + Au_b[b];
  // 3. Closed boundary curve: edge b runs from boundary[b] to boundary[b+1] (u_B = 0: l̃ = l).
  std::vector<double> len(nb);
  Eigen::Matrix<double, 2, Eigen::Dynamic> T(2, nb);
  double phi = 0;
  for (int b = 0; b < nb; ++b) {
    if (b > 0) phi += kt[b];
    len[b] = (m.vertices[boundary[(b + 1) % nb]] - m.vertices[boundary[b]]).norm();
    T.col(b) = Eigen::Vector2d(std::cos(phi), std::sin(phi));
  }
  Eigen::VectorXd L(nb), Ninv(nb);
  for (int b = 0; b < nb; ++b) {
    L[b] = len[b];
    Ninv[b] = len[b];  // N = diag(1/l): corrections are proportional to the edge lengths
  }
  const Eigen::Matrix2d G = T * Ninv.asDiagonal() * T.transpose();
  const Eigen::VectorXd Lstar = L - Ninv.asDiagonal() * T.transpose() * G.ldlt().solve(T * L);
  std::vector<Vec2> uv(n, Vec2::Zero());
  Vec2 p = Vec2::Zero();
  for (int b = 0; b < nb; ++b) {
    uv[boundary[b]] = p;
    p += Lstar[b] * T.col(b);
  }
  // 4. Harmonic extension of both coordinates: A_II x_I = −A_IB x_B.
  Eigen::MatrixXd XB(nb, 2);
  for (int b = 0; b < nb; ++b) XB.row(b) = uv[boundary[b]].transpose();
  const Eigen::MatrixXd rhs = -(Abi.transpose() * XB);
  const Eigen::MatrixXd XI = solver.solve(rhs);
  for (int v = 0; v < n; ++v)
    if (!on_boundary[v]) uv[v] = XI.row(local[v]).transpose();
  return uv;
}

/// Similarity normalisation: orientation made positive, area-weighted centroid at 0, flat area =
/// surface area.
void normalise(const core::TriangleMesh& m, std::vector<Vec2>& uv) {
  double flat = 0, surf = 0;
  Vec2 c = Vec2::Zero();
  for (const auto& t : m.faces) {
    const double a = signed_area(uv[t[0]], uv[t[1]], uv[t[2]]);
    flat += a;
    c += a * (uv[t[0]] + uv[t[1]] + uv[t[2]]) / 3.0;
    surf += 0.5 * (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).norm();
  }
  if (!(std::abs(flat) > 0)) throw GeometryError("flattening collapsed the surface to zero area");
  c /= flat;
  const double reflect = flat < 0 ? -1.0 : 1.0;  // a reflection is still a conformal (anti-holomorphic) map
  const double s = std::sqrt(surf / std::abs(flat));
  for (auto& p : uv) p = s * Vec2(reflect * (p.x() - c.x()), p.y() - c.y());
}

/// Jacobian of the affine map flat triangle -> surface triangle, in an orthonormal frame of the
/// surface triangle's plane.
Eigen::Matrix2d face_jacobian(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec2& u0, const Vec2& u1,
                              const Vec2& u2) {
  const Vec3 e1 = x1 - x0, e2 = x2 - x0;
  const Vec3 a = e1.normalized();
  const Vec3 b = (e2 - e2.dot(a) * a).normalized();
  Eigen::Matrix2d X, U;
  X << e1.dot(a), e2.dot(a), e1.dot(b), e2.dot(b);
  U << (u1 - u0).x(), (u2 - u0).x(), (u1 - u0).y(), (u2 - u0).y();
  return X * U.inverse();
}

void measure(Flattening& fl) {
  const auto& m = fl.surface;
  const int nf = static_cast<int>(m.faces.size());
  fl.face_log_scale.assign(nf, 0.0);
  auto& r = fl.report;
  r.flipped_triangles = 0;
  r.qc_max = 1;
  double qc_sum = 0, area_sum = 0;
  std::vector<double> vertex_weight(m.vertices.size(), 0.0);
  fl.vertex_log_scale.assign(m.vertices.size(), 0.0);
  r.log_scale_min = 1e300;
  r.log_scale_max = -1e300;
  for (int f = 0; f < nf; ++f) {
    const auto& t = m.faces[f];
    const double fa = signed_area(fl.uv[t[0]], fl.uv[t[1]], fl.uv[t[2]]);
    const double sa =
        0.5 * (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).norm();
    if (!(fa > 0)) {
      ++r.flipped_triangles;
      continue;
    }
    const Eigen::Matrix2d J = face_jacobian(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], fl.uv[t[0]],
                                            fl.uv[t[1]], fl.uv[t[2]]);
    const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::Matrix2d>(J).singularValues();
    const double qc = s(0) / std::max(s(1), 1e-300);
    r.qc_max = std::max(r.qc_max, qc);
    qc_sum += qc * sa;
    area_sum += sa;
    const double u = 0.5 * std::log(sa / fa);
    fl.face_log_scale[f] = u;
    r.log_scale_min = std::min(r.log_scale_min, u);
    r.log_scale_max = std::max(r.log_scale_max, u);
    for (int v : t) {
      fl.vertex_log_scale[v] += sa * u;
      vertex_weight[v] += sa;
    }
  }
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (vertex_weight[v] > 0) fl.vertex_log_scale[v] /= vertex_weight[v];
  r.qc_mean = area_sum > 0 ? qc_sum / area_sum : 1.0;
  r.area_distortion_ratio = std::exp(2.0 * (r.log_scale_max - r.log_scale_min));
}

}  // namespace

const char* to_string(FlattenMethod m) {
  switch (m) {
    case FlattenMethod::Lscm:
      return "lscm";
    case FlattenMethod::Bff:
      return "bff";
  }
  return "?";
}

FlattenMethod flatten_method_from_string(const std::string& s) {
  if (s == "lscm") return FlattenMethod::Lscm;
  if (s == "bff") return FlattenMethod::Bff;
  throw InvalidInput(str_cat("unknown flattening method \"", s, "\" (expected lscm or bff)"));
}

void FlattenOptions::validate() const {
  UMBRELLA_REQUIRE(max_flipped_triangles >= 0, "max_flipped_triangles must be >= 0");
}

Flattening flatten_conformal(const core::TriangleMesh& surface, const FlattenOptions& options) {
  options.validate();
  Flattening fl;
  fl.surface = surface;
  fl.boundary = boundary_loop(surface);
  fl.uv = options.method == FlattenMethod::Bff ? bff_uv(surface, fl.boundary) : lscm_uv(surface);
  for (std::size_t i = 0; i < fl.uv.size(); ++i)
    if (!fl.uv[i].allFinite())
      throw GeometryError(str_cat("flattening produced a non-finite position at vertex ", i));
  normalise(surface, fl.uv);
  fl.report.method = to_string(options.method);
  measure(fl);
  if (fl.report.flipped_triangles > options.max_flipped_triangles)
    throw GeometryError(
        str_cat("flattening inverted ", fl.report.flipped_triangles, " of ", surface.faces.size(),
                " triangles (allowed: ", options.max_flipped_triangles,
                "); the surface is too far from developable for a free-boundary LSCM map or is badly "
                "triangulated; remesh it more uniformly"));
  // Boundary loop counter-clockwise in uv: with positively oriented faces the boundary half-edges
  // already run counter-clockwise; keep the check cheap and explicit.
  double a = 0;
  for (std::size_t i = 0; i < fl.boundary.size(); ++i) {
    const Vec2& p = fl.uv[fl.boundary[i]];
    const Vec2& q = fl.uv[fl.boundary[(i + 1) % fl.boundary.size()]];
    a += p.x() * q.y() - p.y() * q.x();
  }
  if (a < 0) std::reverse(fl.boundary.begin(), fl.boundary.end());
  return fl;
}

// ---------------------------------------------------------------------------------------------
// FlatMap: uniform bucket grid over the flat triangles.

struct FlatMap::Impl {
  std::vector<Vec2> uv;
  std::vector<Vec3> x;
  std::vector<std::array<int, 3>> faces;
  std::vector<Vec2> boundary;
  Vec2 lo, hi;
  int nx = 1, ny = 1;
  double cell = 1, tol = 0;
  std::vector<std::vector<int>> buckets;

  int clampi(int v, int n) const { return std::clamp(v, 0, n - 1); }
  std::array<int, 2> bucket_of(const Vec2& p) const {
    return {clampi(static_cast<int>(std::floor((p.x() - lo.x()) / cell)), nx),
            clampi(static_cast<int>(std::floor((p.y() - lo.y()) / cell)), ny)};
  }
  Eigen::Vector3d barycentric(int f, const Vec2& p) const {
    const auto& t = faces[f];
    const double A = signed_area(uv[t[0]], uv[t[1]], uv[t[2]]);
    return {signed_area(p, uv[t[1]], uv[t[2]]) / A, signed_area(uv[t[0]], p, uv[t[2]]) / A,
            signed_area(uv[t[0]], uv[t[1]], p) / A};
  }
  int locate(const Vec2& p, Eigen::Vector3d& bary) const {
    if (p.x() < lo.x() - tol || p.y() < lo.y() - tol || p.x() > hi.x() + tol || p.y() > hi.y() + tol)
      return -1;
    const auto b = bucket_of(p);
    const double eps = 1e-9;
    for (int f : buckets[b[1] * nx + b[0]]) {
      const Eigen::Vector3d w = barycentric(f, p);
      if (w.minCoeff() >= -eps) {
        bary = w;
        return f;
      }
    }
    return -1;
  }
};

FlatMap::FlatMap(const Flattening& fl) : impl_(std::make_unique<Impl>()) {
  auto& I = *impl_;
  I.uv = fl.uv;
  I.x = fl.surface.vertices;
  I.faces = fl.surface.faces;
  for (int v : fl.boundary) I.boundary.push_back(fl.uv[v]);
  I.lo = Vec2::Constant(1e300);
  I.hi = Vec2::Constant(-1e300);
  for (const auto& p : I.uv) {
    I.lo = I.lo.cwiseMin(p);
    I.hi = I.hi.cwiseMax(p);
  }
  const Vec2 ext = I.hi - I.lo;
  I.tol = 1e-9 * ext.norm();
  const double n = std::max(1.0, std::sqrt(static_cast<double>(I.faces.size())));
  I.cell = std::max(ext.x(), ext.y()) / n + 1e-300;
  I.nx = std::max(1, static_cast<int>(std::ceil(ext.x() / I.cell)));
  I.ny = std::max(1, static_cast<int>(std::ceil(ext.y() / I.cell)));
  I.buckets.assign(static_cast<std::size_t>(I.nx) * I.ny, {});
  for (int f = 0; f < static_cast<int>(I.faces.size()); ++f) {
    Vec2 a = Vec2::Constant(1e300), b = Vec2::Constant(-1e300);
    for (int v : I.faces[f]) {
      a = a.cwiseMin(I.uv[v]);
      b = b.cwiseMax(I.uv[v]);
    }
    const auto ba = I.bucket_of(a), bb = I.bucket_of(b);
    for (int j = ba[1]; j <= bb[1]; ++j)
      for (int i = ba[0]; i <= bb[0]; ++i) I.buckets[j * I.nx + i].push_back(f);
  }
}
FlatMap::~FlatMap() = default;
FlatMap::FlatMap(FlatMap&&) noexcept = default;
FlatMap& FlatMap::operator=(FlatMap&&) noexcept = default;

bool FlatMap::contains(const Vec2& p) const {
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  return impl_->locate(p, w) >= 0;
}

Vec3 FlatMap::lift(const Vec2& p) const {
  const auto& I = *impl_;
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  int f = I.locate(p, w);
  if (f < 0) {
    // Outside: the affine map of the nearest triangle, extrapolated (a linear scan; only rim
    // points of cells kept by the centroid clip policy get here).
    double best = 1e300;
    for (int g = 0; g < static_cast<int>(I.faces.size()); ++g) {
      Eigen::Vector3d b = I.barycentric(g, p).cwiseMax(0.0);
      b /= b.sum();
      const auto& t = I.faces[g];
      const Vec2 q = b[0] * I.uv[t[0]] + b[1] * I.uv[t[1]] + b[2] * I.uv[t[2]];
      const double d = (q - p).squaredNorm();
      if (d < best) {
        best = d;
        f = g;
        w = I.barycentric(g, p);  // unclamped: the nearest triangle's affine map, extrapolated
      }
    }
  }
  const auto& t = I.faces[f];
  return w[0] * I.x[t[0]] + w[1] * I.x[t[1]] + w[2] * I.x[t[2]];
}

const std::vector<Vec2>& FlatMap::boundary_polygon() const {
  return impl_->boundary;
}
std::pair<Vec2, Vec2> FlatMap::bounds() const {
  return {impl_->lo, impl_->hi};
}

}  // namespace umbrella::design
