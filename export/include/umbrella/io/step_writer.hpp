#pragma once
// STEP export through an XCAF document (STEPCAFControl_Writer) so that every part keeps its
// name and colour; the plain STEPControl_Writer drops both. Units: millimetres, set explicitly.
#include <array>
#include <string>
#include <vector>

#include "umbrella/io/step_solid.hpp"

namespace umbrella::io {

using Rgb = std::array<double, 3>;  ///< linear RGB in [0, 1]

struct StepPart {
  std::string name;      ///< product name, e.g. "U012/plate-top"
  Solid solid;           ///< in world coordinates (mm)
  std::string material;  ///< written as part of the product description
  Rgb color{0.7, 0.7, 0.7};
};

struct StepOptions {
  /// Application protocol; "AP214" (default, AP214IS), "AP203" or "AP242".
  std::string schema = "AP214";
  /// Name of the root assembly product, also the FILE_NAME of the header (whose originating
  /// system is "umbrella-fab <version>").
  std::string assembly_name = "umbrella-mesh";
  /// Write 2-D parameter curves of edges on faces (write.surfacecurve.mode). Off by default: the
  /// parts are planar-faced, readers recompute them, and the file is half the size.
  bool write_pcurves = false;
  void validate() const;  ///< throws InvalidInput naming `schema`
};

struct StepReport {
  int parts = 0;
  double total_volume_mm3 = 0;
};

/// Writes one assembly with one named, coloured product per part, atomically. Throws IoError
/// when the transfer or the write fails (never a silent fallback), GeometryError for an empty
/// or invalid solid (naming the part).
StepReport write_step(const std::string& path, const std::vector<StepPart>& parts,
                      const StepOptions& options = {});

/// One simple shape read back from a STEP file.
struct StepReadPart {
  std::string name;
  Solid solid;
  bool has_color = false;
  Rgb color{0, 0, 0};
};
/// Reads a STEP file with STEPCAFControl_Reader (names and colours on); returns every simple
/// (non-assembly) shape in file order. Throws IoError.
std::vector<StepReadPart> read_step(const std::string& path);
/// The length unit a STEP file declares ("MM", "INCH", ...) as seen by the reader.
std::string step_file_length_unit(const std::string& path);

}  // namespace umbrella::io
