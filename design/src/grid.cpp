#include "umbrella/design/grid.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <queue>

#include "umbrella/core/error.hpp"

namespace umbrella::design {
using core::Vec2;

void GridOptions::validate() const {
  if (cell_size)
    UMBRELLA_REQUIRE(std::isfinite(*cell_size) && *cell_size > 0, "grid cell size must be > 0, got ",
                     *cell_size);
  UMBRELLA_REQUIRE(cells_across >= 1 && cells_across <= 10000, "cells across must lie in [1, 10000], got ",
                   cells_across);
  UMBRELLA_REQUIRE(std::isfinite(rotation_deg), "grid rotation must be finite");
  UMBRELLA_REQUIRE(offset.allFinite(), "grid offset must be finite");
}

GridAdjacency grid_adjacency(const std::vector<std::array<int, 3>>& cells) {
  std::map<std::pair<int, int>, std::vector<std::array<int, 2>>> by_edge;
  for (int c = 0; c < static_cast<int>(cells.size()); ++c)
    for (int k = 0; k < 3; ++k) {
      const int a = cells[c][k], b = cells[c][(k + 1) % 3];
      by_edge[{std::min(a, b), std::max(a, b)}].push_back({c, k});
    }
  GridAdjacency adj;
  for (const auto& e : by_edge) {
    if (e.second.size() == 2)
      adj.neighbours.push_back(
          {std::min(e.second[0][0], e.second[1][0]), std::max(e.second[0][0], e.second[1][0])});
    else
      for (const auto& ck : e.second) adj.boundary_edges.push_back(ck);
  }
  std::sort(adj.neighbours.begin(), adj.neighbours.end());
  std::sort(adj.boundary_edges.begin(), adj.boundary_edges.end());
  return adj;
}

namespace {
/// Keeps the largest edge-connected group of cells; returns the number dropped.
int keep_largest_group(std::vector<std::array<int, 3>>& cells) {
  const int n = static_cast<int>(cells.size());
  const auto adj = grid_adjacency(cells);
  std::vector<std::vector<int>> nb(n);
  for (const auto& p : adj.neighbours) {
    nb[p[0]].push_back(p[1]);
    nb[p[1]].push_back(p[0]);
  }
  std::vector<int> group(n, -1);
  std::vector<int> sizes;
  for (int s = 0; s < n; ++s) {
    if (group[s] >= 0) continue;
    const int g = static_cast<int>(sizes.size());
    sizes.push_back(0);
    std::queue<int> q;
    q.push(s);
    group[s] = g;
    while (!q.empty()) {
      const int c = q.front();
      q.pop();
      ++sizes[g];
      for (int d : nb[c])
        if (group[d] < 0) {
          group[d] = g;
          q.push(d);
        }
    }
  }
  if (sizes.size() <= 1) return 0;
  const int best = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  std::vector<std::array<int, 3>> kept;
  for (int c = 0; c < n; ++c)
    if (group[c] == best) kept.push_back(cells[c]);
  const int dropped = n - static_cast<int>(kept.size());
  cells = std::move(kept);
  return dropped;
}
}  // namespace

GridOverlay overlay_grid(const FlatMap& flat, const GridOptions& options) {
  options.validate();
  GridOverlay g;
  g.rotation_rad = options.rotation_deg * M_PI / 180.0;
  const Eigen::Rotation2Dd R(g.rotation_rad);
  const auto& poly = flat.boundary_polygon();
  // Width of the flat domain along the rotated x axis.
  const Vec2 ax = R * Vec2::UnitX();
  double wmin = 1e300, wmax = -1e300;
  for (const auto& p : poly) {
    wmin = std::min(wmin, p.dot(ax));
    wmax = std::max(wmax, p.dot(ax));
  }
  g.cell_size = options.cell_size ? *options.cell_size : (wmax - wmin) / options.cells_across;
  const double l = g.cell_size;
  const Vec2 a1 = R * Vec2(l, 0), a2 = R * Vec2(0.5 * l, 0.5 * std::sqrt(3.0) * l);
  // The flat map is centred at its centroid; a cell anchor moves the up-triangle (0,0),(1,0),(0,1)'s
  // centroid (a1 + a2)/3 there.
  const Vec2 origin =
      options.offset - (options.anchor == GridOptions::Anchor::Cell ? Vec2((a1 + a2) / 3.0) : Vec2::Zero());
  Eigen::Matrix2d A;
  A.col(0) = a1;
  A.col(1) = a2;
  const Eigen::Matrix2d Ainv = A.inverse();
  const auto [lo, hi] = flat.bounds();
  int imin = 1 << 30, imax = -(1 << 30), jmin = 1 << 30, jmax = -(1 << 30);
  for (const Vec2& c : {lo, hi, Vec2(lo.x(), hi.y()), Vec2(hi.x(), lo.y())}) {
    const Vec2 ij = Ainv * (c - origin);
    imin = std::min(imin, static_cast<int>(std::floor(ij.x())) - 1);
    imax = std::max(imax, static_cast<int>(std::ceil(ij.x())) + 1);
    jmin = std::min(jmin, static_cast<int>(std::floor(ij.y())) - 1);
    jmax = std::max(jmax, static_cast<int>(std::ceil(ij.y())) + 1);
  }
  UMBRELLA_REQUIRE(static_cast<double>(imax - imin) * (jmax - jmin) < 4e7, "grid cell size ", l,
                   " is too small for the flattened surface (", (hi - lo).norm(), " across)");
  const int ni = imax - imin + 1, nj = jmax - jmin + 1;
  std::vector<signed char> inside(static_cast<std::size_t>(ni) * nj, -1);
  auto point = [&](int i, int j) { return Vec2(origin + i * a1 + j * a2); };
  auto is_inside = [&](int i, int j) {
    signed char& s = inside[static_cast<std::size_t>(j - jmin) * ni + (i - imin)];
    if (s < 0) s = flat.contains(point(i, j)) ? 1 : 0;
    return s == 1;
  };
  std::map<std::pair<int, int>, int> vid;
  auto vertex = [&](int i, int j) {
    auto [it, inserted] = vid.emplace(std::make_pair(i, j), static_cast<int>(g.vertices.size()));
    if (inserted) g.vertices.push_back(point(i, j));
    return it->second;
  };
  std::vector<std::array<std::pair<int, int>, 3>> kept;
  for (int j = jmin; j < jmax; ++j)
    for (int i = imin; i < imax; ++i) {
      // "Up" (i,j),(i+1,j),(i,j+1) and "down" (i+1,j),(i+1,j+1),(i,j+1): both counter-clockwise.
      const std::array<std::array<std::pair<int, int>, 3>, 2> tris{
          {{{{i, j}, {i + 1, j}, {i, j + 1}}}, {{{i + 1, j}, {i + 1, j + 1}, {i, j + 1}}}}};
      for (const auto& t : tris) {
        int n_in = 0;
        for (const auto& v : t) n_in += is_inside(v.first, v.second);
        const bool keep =
            options.clip == GridOptions::Clip::Corners
                ? n_in == 3
                : flat.contains((point(t[0].first, t[0].second) + point(t[1].first, t[1].second) +
                                 point(t[2].first, t[2].second)) /
                                3.0);
        if (keep)
          kept.push_back(t);
        else if (n_in > 0)
          ++g.cells_outside;
      }
    }
  for (const auto& t : kept)
    g.cells.push_back(
        {vertex(t[0].first, t[0].second), vertex(t[1].first, t[1].second), vertex(t[2].first, t[2].second)});
  UMBRELLA_REQUIRE(!g.cells.empty(), "no grid cell of size ", l,
                   " fits inside the flattened surface; use a smaller cell size or more cells across");
  g.cells_disconnected = keep_largest_group(g.cells);
  // Drop vertices no longer used, keeping the order stable.
  std::vector<int> remap(g.vertices.size(), -1);
  std::vector<Vec2> used;
  for (auto& c : g.cells)
    for (int& v : c) {
      if (remap[v] < 0) {
        remap[v] = static_cast<int>(used.size());
        used.push_back(g.vertices[v]);
      }
      v = remap[v];
    }
  g.vertices = std::move(used);
  return g;
}

}  // namespace umbrella::design
