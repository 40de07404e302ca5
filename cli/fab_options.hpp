#pragma once
// The sizes of a CNC stock sheet and of an SLS build volume as `layout` takes them on the command
// line (--sheet, --bed) and `run` from its settings (fabrication.sheet, fabrication.bed): "WxH"
// and "WxDxH", millimetres.
#include <string>
#include <vector>

#include "umbrella/fab/layout/bed_layout.hpp"
#include "umbrella/fab/layout/layout.hpp"

namespace umbrella::cli {

/// "0,90,180,270" or "free" (every 15°). Throws InvalidInput naming --rotations.
std::vector<double> parse_rotations(const std::string& text);
/// "1000x600" -> {1000, 600}; `count` numbers expected. Throws InvalidInput naming `option`.
std::vector<double> parse_dimensions(const std::string& text, int count, const std::string& option);

/// Sets the sheet's width and height from "WxH"; `field` names the setting in messages.
void set_sheet_size(fab::LayoutOptions& opt, const std::string& wh, const std::string& field);
/// Sets the build volume from "WxDxH"; an empty text keeps the size `opt` has (the profile's).
void set_bed_size(fab::BedOptions& opt, const std::string& whd, const std::string& field);

}  // namespace umbrella::cli
