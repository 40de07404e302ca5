// Sheet and bed sizes from text (see fab_options.hpp).
#include "fab_options.hpp"

namespace umbrella::cli {

void set_sheet_size(fab::LayoutOptions& opt, const std::string& wh, const std::string& field) {
  const auto size = fab::parse_dimensions(wh, 2, field);
  opt.sheet_width_mm = size[0];
  opt.sheet_height_mm = size[1];
}

void set_bed_size(fab::BedOptions& opt, const std::string& whd, const std::string& field) {
  if (whd.empty()) return;
  const auto size = fab::parse_dimensions(whd, 3, field);
  opt.width_mm = size[0];
  opt.depth_mm = size[1];
  opt.height_mm = size[2];
}

}  // namespace umbrella::cli
