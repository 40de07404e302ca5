#pragma once
// Overlay of a regular equilateral-triangle grid on the flattened surface (paper §5.1). Each kept
// triangle becomes the footprint of one umbrella; triangles sharing an edge are linked by an
// X-joint pair of beams (paper Fig. 3).
//
// Clip policy (GridOptions::clip): by default a grid triangle is kept when all three of its
// vertices lie inside the flattened surface (every umbrella lies on the target). The "centroid"
// policy keeps a triangle whose centroid lies inside (the grid then reaches the rim, as the authors'
// designs do; corners outside are lifted to the nearest point of the flat domain). Of the kept triangles only
// the largest edge-connected group is used (a design must be one connected linkage); the report counts what
// was dropped.
#include <array>
#include <optional>
#include <vector>

#include "umbrella/core/geometry.hpp"
#include "umbrella/design/flatten.hpp"

namespace umbrella::design {

struct GridOptions {
  /// Edge length of a grid triangle in flat units (the normalised flat map: mm on average, see
  /// Flattening). When unset, it is width / cells_across.
  std::optional<double> cell_size;
  /// Number of triangle edges across the flat domain's width measured along the rotated grid
  /// x axis (used when cell_size is unset). Default 6.
  int cells_across = 6;
  /// Rotation of the grid, degrees, counter-clockwise. Default 0: one edge family along flat x.
  double rotation_deg = 0;
  /// Shift of the grid in flat units, applied after the anchor. Default (0, 0).
  core::Vec2 offset = core::Vec2::Zero();
  /// What sits at the flat centroid before the offset: a grid vertex (default, six cells around
  /// the centre) or the centroid of a cell (one central umbrella, as in the authors' dome).
  enum class Anchor { Vertex, Cell } anchor = Anchor::Vertex;
  /// Which cells are kept (see the file comment). Default: all three corners inside.
  enum class Clip { Corners, Centroid } clip = Clip::Corners;
  void validate() const;
};

struct GridOverlay {
  std::vector<core::Vec2> vertices;       ///< flat coordinates
  std::vector<std::array<int, 3>> cells;  ///< counter-clockwise grid triangles
  double cell_size = 0;                   ///< flat units
  double rotation_rad = 0;
  int cells_outside = 0;       ///< candidate triangles touching the domain but not inside it
  int cells_disconnected = 0;  ///< inside, but not edge-connected to the largest group
};

/// Overlays the grid. Throws InvalidInput when no cell fits (cell size too large).
GridOverlay overlay_grid(const FlatMap& flat, const GridOptions& options);

/// Pairs of cells sharing an edge, and the edges lying on the boundary of the cell set
/// (cell, local edge k = vertices (k, k+1)).
struct GridAdjacency {
  std::vector<std::array<int, 2>> neighbours;      ///< (cell a, cell b), a < b
  std::vector<std::array<int, 2>> boundary_edges;  ///< (cell, k)
};
GridAdjacency grid_adjacency(const std::vector<std::array<int, 3>>& cells);

}  // namespace umbrella::design
