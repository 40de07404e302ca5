#pragma once
// Process profiles: how a design becomes physical parts (paper §6.1; method-notes §5). Shipped as
// user-editable JSON files in fab/profiles/ (sls-pa12.json, cnc-pp-pmma.json). Every length is
// millimetres. Loading validates every field and names the bad one in the InvalidInput message.
#include <array>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "umbrella/core/design.hpp"
#include "umbrella/io/stl_io.hpp"

namespace umbrella::fab {

enum class Process {
  Sls,  ///< one-piece powder-bed print of the compact rest state (living hinges)
  Cnc,  ///< 2-D milled arm pairs and plates, assembled by friction-fit clips
};
const char* to_string(Process p);

struct MaterialSpec {
  std::string name = "PA12";
  std::array<double, 3> color{0.8, 0.8, 0.8};  ///< RGB in [0, 1] (STEP colour)
  double density_kg_m3 = 1010;                 ///< for the BOM mass column
};

/// Milling tool and feeds (CNC only).
struct ToolSpec {
  double diameter_mm = 2.0;        ///< flat end mill; its radius is the toolpath offset
  double step_down_mm = 1.0;       ///< depth per pass
  double stepover_fraction = 0.4;  ///< pocket clearing: ring spacing / diameter, (0, 1]
  double feed_mm_min = 800;
  double plunge_mm_min = 200;
  double spindle_rpm = 18000;
};

/// Holding tabs on through-cuts (CNC only): material bridges that keep parts in the sheet.
struct TabSpec {
  bool enabled = true;
  int count = 2;           ///< tabs per outside contour (>= 1 when enabled)
  double width_mm = 3.0;   ///< along the toolpath
  double height_mm = 1.0;  ///< material left under the tab
};

/// G-code output (CNC only, `export --gcode`). Coordinates: Z0 = top face of the stock, Z up;
/// X0 Y0 = the sheet corner of the DXF.
struct GcodeSpec {
  double safe_z_mm = 5.0;        ///< rapid height above the stock between contours, (0, 100]
  double breakthrough_mm = 0.2;  ///< through-cuts go this far below the sheet's bottom, [0, 1]
  double spindle_dwell_s = 2.0;  ///< pause after M3 for the spindle to reach speed, [0, 60] s
};

/// Grain / orientation constraint of a CNC part on its stock sheet (profile key `grain`, e.g.
/// `"grain": {"arm": "along_x"}`; CNC only). A part's *reference axis* must end parallel to the
/// sheet's x or y axis (within 1e-6 rad), so only the rotations that keep it there are tried:
///   * arm pairs (`arm`): the beams' long axis (local y of the arm-pair outline, parts.hpp), so
///     the grain of an extruded PP sheet can run along the beams that bend;
///   * plates (`plate`): the design's x axis in the rest state (local x of the plate outline), so
///     every plate of a veneered or printed sheet shows the same grain.
/// Mirroring (pockets milled from the other face) keeps an axis parallel to itself.
enum class GrainDirection { Any, AlongX, AlongY };
/// "any", "along_x", "along_y".
const char* to_string(GrainDirection g);
struct GrainSpec {
  GrainDirection arm = GrainDirection::Any;
  GrainDirection plate = GrainDirection::Any;
  bool constrained() const { return arm != GrainDirection::Any || plate != GrainDirection::Any; }
};

/// Design rules of a typical PA12 SLS/MJF service (SLS only).
struct DesignRules {
  double min_wall_mm = 1.0;
  double hinge_min_mm = 0.3;
  double hinge_max_mm = 0.5;
  double clearance_min_mm = 0.5;  ///< required gap for small parts (<= 50 mm)
  double clearance_max_mm = 0.8;  ///< required gap for large parts (>= 150 mm)
  double tolerance_mm = 0.3;      ///< ± dimensional tolerance of the process
  /// Required gap for a part of largest dimension `size_mm` (linear between 50 and 150 mm).
  double required_clearance(double size_mm) const;
};

struct ProcessProfile {
  std::string name = "sls-pa12";
  Process process = Process::Sls;
  std::string source;  ///< file the profile was read from

  double plate_thickness_mm = 3.0;  ///< plate material thickness
  double arm_thickness_mm = 0;      ///< arm sheet thickness; 0 = take the design's t (SLS)
  double hinge_thickness_mm = 0.4;  ///< flexure (living hinge) thickness left by a pocket
  double x_hinge_length_mm = 4.0;   ///< extent of the X-joint flexure across the beams, along the arm
  double t_hinge_length_mm = 2.0;   ///< extent of a T-joint flexure along the arm
  bool t_hinge_pockets = true;      ///< mill/print flexures at the T-joints
  double clearance_mm = 0.6;        ///< gap between plates and beams that pass them
  double slot_wall_mm = 2.0;        ///< plate material around an arm slot
  double slot_fit_mm = 0.0;         ///< slot size − arm size (< 0: interference/friction fit)
  double spacer_width_mm = 8.0;     ///< across-flats of the hexagonal spacer
  /// Depth of the round socket in each plate's inner face that locates the spacer's end (0: none,
  /// the spacer held by friction or glue alone). The arms push the plates sideways with up to
  /// about 7 times the spacer's compression, beyond what friction holds (issue 18, the spacer
  /// check), so a built structure needs its spacers located; the spacer is longer by both depths.
  double spacer_socket_depth_mm = 0;
  double spacer_socket_clearance_mm = 0.2;             ///< socket radius − the spacer's corner radius
  double sheet_width_mm = 600, sheet_height_mm = 400;  ///< CNC stock sheet
  double part_spacing_mm = 3.0;  ///< gap between toolpaths of neighbouring parts on a sheet
  /// SLS build volume (x, y, z) for `layout`, and the smallest gap between printed bodies in it.
  double bed_width_mm = 340, bed_depth_mm = 340, bed_height_mm = 600;
  double bed_gap_mm = 3.0;
  bool dogbones = true;  ///< dogbones in inside corners of slots (CNC)

  MaterialSpec arm_material, plate_material, spacer_material;
  ToolSpec tool;
  TabSpec tabs;
  GcodeSpec gcode;
  GrainSpec grain;  ///< CNC sheet orientation constraints (default: none)
  DesignRules rules;
  io::MeshOptions mesh;

  /// Throws InvalidInput naming the first bad field ("<source>: plate_thickness_mm: ...").
  void validate() const;
  /// Checks against a design: arm thickness, flexure thinner than the arm, tool narrower than
  /// the narrowest slot. Throws InvalidInput naming the field.
  void validate_for(const core::Design& d) const;
  /// Arm thickness actually used for design `d`.
  double arm_thickness(const core::Design& d) const;
};

/// Folder of the shipped profiles (compile definition baked from the source tree).
std::string builtin_profile_dir();
/// `name_or_path` is a shipped profile name ("sls-pa12", "cnc-pp-pmma") or a FILE.json path.
ProcessProfile load_profile(const std::string& name_or_path);
ProcessProfile profile_from_json(const nlohmann::json& j, const std::string& source);
nlohmann::json profile_to_json(const ProcessProfile& p);

}  // namespace umbrella::fab
