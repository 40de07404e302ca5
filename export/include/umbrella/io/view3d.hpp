#pragma once
// The interactive 3D view of report.html: three.js (Debian libjs-three, embedded in the program)
// and the structure's geometry, written once as compact typed arrays in base64, in one
// self-contained page. Scenes: deviation from the target (with the target surface translucent),
// plate forces, stiffness modes (animated), the flat rest state, and a slider along the
// deployment path. Orbit, pan, zoom, camera presets; pointing at (or clicking) a beam, plate or spacer shows
// its umbrella's id (as in the BOM and the assembly map), heights, deviation and force.
//
// The page's URL fragment selects a view for tests and links: "#view3d=top" (camera preset iso,
// top, front or side), "&scene=force" (deviation, force, mode, rest, path), "&solo" (the view
// fills the window), "&check" (draw every scene once and click a plate: for tests). Once drawn,
// the page marks <html data-view3d="webgl" (or "no-webgl") data-view3d-pixels="N"> (canvas
// pixels that are not background), data-view3d-resources (resources fetched: 0), and with
// "&check" data-view3d-scenes ("deviation:N force:N ..."), data-view3d-camera-change ("iso/top:
// differing pixels/all pixels") and data-view3d-pick (the click's text).
#include <array>
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::io {

struct View3dScene {
  /// Positions of every point, mm (x, y, z per point), in one configuration.
  struct Frame {
    std::vector<float> xyz;
    double deployment_fraction = 1;  ///< 0 = rest, 1 = deployed
    bool converged = true;
  };
  /// A stiffness mode: displacement per point, scaled to a largest motion of 1.
  struct Mode {
    std::string label;
    std::vector<float> dxyz;
  };
  struct Plate {
    std::string id;  ///< "U012/plate-top", as in the BOM
    int umbrella = -1;
    bool top = true;
    int centre = -1;                            ///< point index of the plate centre
    std::vector<std::array<int, 3>> triangles;  ///< point indices
    double deviation_mm = 0;                    ///< of the plate-centre midsurface sample
    double compressive_n = 0;                   ///< < 0: tension, which a spacer cannot hold
  };
  struct Umbrella {
    std::string id;  ///< "U012"
    double top_height_mm = 0, bottom_height_mm = 0;
    int top_plate = -1, bottom_plate = -1;  ///< indices into plates
  };
  /// Points 0.. are the beams' centreline points, beam b taking beam_sizes[b] consecutive ones;
  /// then any others (plate centres).
  std::size_t points = 0;
  std::vector<int> beam_sizes;
  std::vector<int> beam_umbrella;  ///< the umbrella a beam belongs to (-1: none)
  std::vector<bool> beam_is_plate;
  double beam_radius_mm = 2;
  std::vector<Plate> plates;
  std::vector<Umbrella> umbrellas;
  std::vector<float> point_deviation_mm;  ///< per point, in the deployed frame
  double deviation_max_mm = 0;            ///< top of the colour scale
  Frame deployed, rest;
  std::vector<Frame> path;  ///< rest to deployed (and past it)
  std::vector<Mode> modes;
  core::TriangleMesh target;  ///< mm; may be empty
  /// Throws InvalidInput when sizes disagree or a coordinate is not finite.
  void validate() const;
};

/// The view's markup, data and script (three.js included) for a page; see HtmlReport::view3d.
std::string view3d_html(const View3dScene& scene);

}  // namespace umbrella::io
