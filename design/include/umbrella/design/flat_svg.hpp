#pragma once
// SVG plot of a design's flat stage: the flattened surface (outline and triangles), the grid
// overlay with each cell filled by its scale factor σ, a colour bar and the units.
#include <string>

#include "umbrella/design/from_target.hpp"

namespace umbrella::design {

/// Writes the plot atomically. Coordinates are flat units (mm on average, see Flattening).
void write_flat_svg(const std::string& path, const DesignResult& result);

}  // namespace umbrella::design
