// Sheet and bed sizes from text (see fab_options.hpp).
#include "fab_options.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "umbrella/core/error.hpp"

namespace umbrella::cli {

namespace {
// A whole token read as a finite number (std::stod may stop early or throw).
bool parse_number(const std::string& tok, double& v) {
  std::size_t used = 0;
  try {
    v = std::stod(tok, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == tok.size() && !tok.empty() && std::isfinite(v);
}
}  // namespace

std::vector<double> parse_rotations(const std::string& text) {
  if (text == "free") {
    std::vector<double> r;
    for (int k = 0; k < 24; ++k) r.push_back(15.0 * k);
    return r;
  }
  std::vector<double> out;
  std::stringstream ss(text);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    double v = 0;
    UMBRELLA_REQUIRE(parse_number(tok, v), "--rotations: '", tok,
                     "' is not an angle in degrees (expected e.g. 0,90,180,270 or free)");
    out.push_back(v);
  }
  UMBRELLA_REQUIRE(!out.empty(), "--rotations: no angle given in '", text, "'");
  return out;
}

std::vector<double> parse_dimensions(const std::string& text, int count, const std::string& option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string tok;
  while (std::getline(ss, tok, 'x')) {
    double v = 0;
    UMBRELLA_REQUIRE(parse_number(tok, v) && v > 0, option, ": '", text, "' is not a size in mm like ",
                     count == 2 ? "1000x600" : "340x340x600");
    out.push_back(v);
  }
  UMBRELLA_REQUIRE(static_cast<int>(out.size()) == count, option, ": '", text, "' needs ", count,
                   " sizes separated by 'x'");
  return out;
}

void set_sheet_size(fab::LayoutOptions& opt, const std::string& wh, const std::string& field) {
  const auto size = parse_dimensions(wh, 2, field);
  opt.sheet_width_mm = size[0];
  opt.sheet_height_mm = size[1];
}

void set_bed_size(fab::BedOptions& opt, const std::string& whd, const std::string& field) {
  if (whd.empty()) return;
  const auto size = parse_dimensions(whd, 3, field);
  opt.width_mm = size[0];
  opt.depth_mm = size[1];
  opt.height_mm = size[2];
}

}  // namespace umbrella::cli
