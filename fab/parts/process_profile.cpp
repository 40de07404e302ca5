#include "umbrella/fab/parts/process_profile.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "umbrella/core/error.hpp"
#include "umbrella/io/json_io.hpp"

#ifndef UMBRELLA_FAB_PROFILE_DIR
#define UMBRELLA_FAB_PROFILE_DIR ""
#endif

namespace umbrella::fab {

using nlohmann::json;

const char* to_string(Process p) {
  return p == Process::Sls ? "sls" : "cnc";
}

const char* to_string(GrainDirection g) {
  switch (g) {
    case GrainDirection::AlongX:
      return "along_x";
    case GrainDirection::AlongY:
      return "along_y";
    case GrainDirection::Any:
      break;
  }
  return "any";
}

double DesignRules::required_clearance(double size_mm) const {
  const double f = std::clamp((size_mm - 50.0) / 100.0, 0.0, 1.0);
  return clearance_min_mm + f * (clearance_max_mm - clearance_min_mm);
}

std::string builtin_profile_dir() {
  return UMBRELLA_FAB_PROFILE_DIR;
}

namespace {

// Reads fields of one JSON object, remembering which keys were used so unknown
// keys (typos) are reported instead of silently ignored.
class Fields {
 public:
  Fields(const json& j, std::string where) : j_(j), where_(std::move(where)) {
    UMBRELLA_REQUIRE(j.is_object(), where_, ": expected a JSON object");
  }
  std::string path(const std::string& key) const { return where_ + key; }
  void number(const char* key, double& v) {
    if (read(key, v, &json::is_number, "a number"))
      UMBRELLA_REQUIRE(std::isfinite(v), path(key), ": must be finite");
  }
  /// number() for each (key, field) in order.
  void numbers(std::initializer_list<std::pair<const char*, double*>> fields) {
    for (const auto& [key, v] : fields) number(key, *v);
  }
  void integer(const char* key, int& v) { read(key, v, &json::is_number_integer, "an integer"); }
  void boolean(const char* key, bool& v) { read(key, v, &json::is_boolean, "true or false"); }
  void string(const char* key, std::string& v) { read(key, v, &json::is_string, "a string"); }
  void color(const char* key, std::array<double, 3>& c) {
    const json* field = object(key);
    if (!field) return;
    const json& a = *field;
    UMBRELLA_REQUIRE(a.is_array() && a.size() == 3, path(key), ": expected [r, g, b]");
    for (int k = 0; k < 3; ++k) {
      UMBRELLA_REQUIRE(a[k].is_number() && a[k].get<double>() >= 0 && a[k].get<double>() <= 1, path(key),
                       ": colour components must be numbers in [0, 1]");
      c[k] = a[k].get<double>();
    }
  }
  const json* object(const char* key) {
    used_.insert(key);
    return j_.contains(key) ? &j_.at(key) : nullptr;
  }
  void ignore(const char* key) { used_.insert(key); }
  /// The object `key` read by `fields` (a callable taking Fields&), its unknown
  /// keys refused.
  template <class ReadFields>
  void nested(const char* key, ReadFields&& fields) {
    if (const json* o = object(key)) {
      Fields f(*o, where_ + key + ".");
      fields(f);
      f.reject_unknown();
    }
  }
  void reject_unknown() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      UMBRELLA_REQUIRE(used_.count(it.key()), path(it.key()), ": unknown field");
  }

 private:
  // Marks `key` used; when present, checks its type (`is_type`, else "<key>:
  // expected <what>") and reads it into v. Returns whether it was present.
  template <class T>
  bool read(const char* key, T& v, bool (json::*is_type)() const noexcept, const char* what) {
    const json* field = object(key);
    if (!field) return false;
    UMBRELLA_REQUIRE(((*field).*is_type)(), path(key), ": expected ", what);
    v = field->get<T>();
    return true;
  }

  const json& j_;
  std::string where_;
  std::set<std::string> used_;
};

void read_material(Fields& f, MaterialSpec& m) {
  f.string("name", m.name);
  f.color("color", m.color);
  f.number("density_kg_m3", m.density_kg_m3);
}

// `grain.<key>`: one of the GrainDirection names; anything else is refused
// naming the field.
void read_grain(Fields& f, const char* key, GrainDirection& g) {
  std::string v = to_string(g);
  f.string(key, v);
  for (GrainDirection d : {GrainDirection::Any, GrainDirection::AlongX, GrainDirection::AlongY})
    if (v == to_string(d)) {
      g = d;
      return;
    }
  throw InvalidInput(
      str_cat(f.path(key), ": unknown value \"", v, "\" (expected \"any\", \"along_x\" or \"along_y\")"));
}

std::string field(const ProcessProfile& p, const std::string& key) {
  return (p.source.empty() ? p.name : p.source) + ": " + key;
}

void require_positive(const ProcessProfile& p, const char* key, double v) {
  UMBRELLA_REQUIRE(std::isfinite(v) && v > 0, field(p, key), ": must be > 0 (got ", v, ")");
}

}  // namespace

ProcessProfile profile_from_json(const json& j, const std::string& source) {
  ProcessProfile p;
  p.source = source;
  Fields f(j, source + ": ");
  std::string format, process, units;
  int version = 1;
  f.string("format", format);
  f.integer("version", version);
  f.string("units", units);
  f.ignore("description");
  UMBRELLA_REQUIRE(format == "umbrella-fab/process-profile", source,
                   ": format: expected \"umbrella-fab/process-profile\" (got \"", format, "\")");
  UMBRELLA_REQUIRE(version == 1, source, ": version: unsupported ", version);
  UMBRELLA_REQUIRE(units == "mm", source, ": units: expected \"mm\" (got \"", units, "\")");
  f.string("name", p.name);
  f.string("process", process);
  UMBRELLA_REQUIRE(process == "sls" || process == "cnc", source,
                   ": process: expected \"sls\" or \"cnc\" (got \"", process, "\")");
  p.process = process == "sls" ? Process::Sls : Process::Cnc;
  f.number("plate_thickness_mm", p.plate_thickness_mm);
  f.number("arm_thickness_mm", p.arm_thickness_mm);
  f.number("hinge_thickness_mm", p.hinge_thickness_mm);
  f.number("x_hinge_length_mm", p.x_hinge_length_mm);
  f.number("t_hinge_length_mm", p.t_hinge_length_mm);
  f.boolean("t_hinge_pockets", p.t_hinge_pockets);
  f.number("clearance_mm", p.clearance_mm);
  f.number("slot_wall_mm", p.slot_wall_mm);
  f.number("slot_fit_mm", p.slot_fit_mm);
  f.number("spacer_width_mm", p.spacer_width_mm);
  f.number("spacer_socket_depth_mm", p.spacer_socket_depth_mm);
  f.number("spacer_socket_clearance_mm", p.spacer_socket_clearance_mm);
  f.number("sheet_width_mm", p.sheet_width_mm);
  f.number("sheet_height_mm", p.sheet_height_mm);
  f.number("part_spacing_mm", p.part_spacing_mm);
  f.number("bed_width_mm", p.bed_width_mm);
  f.number("bed_depth_mm", p.bed_depth_mm);
  f.number("bed_height_mm", p.bed_height_mm);
  f.number("bed_gap_mm", p.bed_gap_mm);
  f.boolean("dogbones", p.dogbones);
  f.nested("materials", [&](Fields& fm) {
    fm.nested("arm", [&](Fields& m) { read_material(m, p.arm_material); });
    fm.nested("plate", [&](Fields& m) { read_material(m, p.plate_material); });
    fm.nested("spacer", [&](Fields& m) { read_material(m, p.spacer_material); });
  });
  f.nested("tool", [&](Fields& ft) {
    ft.numbers({{"diameter_mm", &p.tool.diameter_mm},
                {"step_down_mm", &p.tool.step_down_mm},
                {"stepover_fraction", &p.tool.stepover_fraction},
                {"feed_mm_min", &p.tool.feed_mm_min},
                {"plunge_mm_min", &p.tool.plunge_mm_min},
                {"spindle_rpm", &p.tool.spindle_rpm}});
  });
  f.nested("tabs", [&](Fields& ft) {
    ft.boolean("enabled", p.tabs.enabled);
    ft.integer("count", p.tabs.count);
    ft.number("width_mm", p.tabs.width_mm);
    ft.number("height_mm", p.tabs.height_mm);
  });
  f.nested("gcode", [&](Fields& fg) {
    fg.numbers({{"safe_z_mm", &p.gcode.safe_z_mm},
                {"breakthrough_mm", &p.gcode.breakthrough_mm},
                {"spindle_dwell_s", &p.gcode.spindle_dwell_s}});
  });
  f.nested("grain", [&](Fields& fg) {
    read_grain(fg, "arm", p.grain.arm);
    read_grain(fg, "plate", p.grain.plate);
  });
  f.nested("rules", [&](Fields& fr) {
    fr.numbers({{"min_wall_mm", &p.rules.min_wall_mm},
                {"hinge_min_mm", &p.rules.hinge_min_mm},
                {"hinge_max_mm", &p.rules.hinge_max_mm},
                {"clearance_min_mm", &p.rules.clearance_min_mm},
                {"clearance_max_mm", &p.rules.clearance_max_mm},
                {"tolerance_mm", &p.rules.tolerance_mm}});
  });
  f.nested("mesh", [&](Fields& fm) {
    fm.number("linear_deflection_mm", p.mesh.linear_deflection_mm);
    fm.number("angular_deflection_rad", p.mesh.angular_deflection_rad);
  });
  f.reject_unknown();
  p.validate();
  return p;
}

void ProcessProfile::validate() const {
  UMBRELLA_REQUIRE(!name.empty(), field(*this, "name"), ": must not be empty");
  require_positive(*this, "plate_thickness_mm", plate_thickness_mm);
  UMBRELLA_REQUIRE(std::isfinite(arm_thickness_mm) && arm_thickness_mm >= 0, field(*this, "arm_thickness_mm"),
                   ": must be >= 0 (0 = the design's thickness; got ", arm_thickness_mm, ")");
  require_positive(*this, "hinge_thickness_mm", hinge_thickness_mm);
  if (arm_thickness_mm > 0)
    UMBRELLA_REQUIRE(hinge_thickness_mm < arm_thickness_mm, field(*this, "hinge_thickness_mm"), ": flexure (",
                     hinge_thickness_mm, " mm) must be thinner than the arm (arm_thickness_mm ",
                     arm_thickness_mm, " mm)");
  require_positive(*this, "x_hinge_length_mm", x_hinge_length_mm);
  require_positive(*this, "t_hinge_length_mm", t_hinge_length_mm);
  require_positive(*this, "clearance_mm", clearance_mm);
  require_positive(*this, "slot_wall_mm", slot_wall_mm);
  UMBRELLA_REQUIRE(std::isfinite(slot_fit_mm) && std::abs(slot_fit_mm) < 1.0, field(*this, "slot_fit_mm"),
                   ": must be within (-1, 1) mm (got ", slot_fit_mm, ")");
  require_positive(*this, "spacer_width_mm", spacer_width_mm);
  UMBRELLA_REQUIRE(std::isfinite(spacer_socket_depth_mm) && spacer_socket_depth_mm >= 0 &&
                       spacer_socket_depth_mm <= 0.5 * plate_thickness_mm,
                   field(*this, "spacer_socket_depth_mm"), ": must lie in [0, plate_thickness_mm / 2] (got ",
                   spacer_socket_depth_mm, ")");
  UMBRELLA_REQUIRE(std::isfinite(spacer_socket_clearance_mm) && spacer_socket_clearance_mm >= 0 &&
                       spacer_socket_clearance_mm < 1.0,
                   field(*this, "spacer_socket_clearance_mm"), ": must lie in [0, 1) mm (got ",
                   spacer_socket_clearance_mm, ")");
  require_positive(*this, "sheet_width_mm", sheet_width_mm);
  require_positive(*this, "sheet_height_mm", sheet_height_mm);
  UMBRELLA_REQUIRE(std::isfinite(part_spacing_mm) && part_spacing_mm >= 0, field(*this, "part_spacing_mm"),
                   ": must be >= 0 (got ", part_spacing_mm, ")");
  require_positive(*this, "bed_width_mm", bed_width_mm);
  require_positive(*this, "bed_depth_mm", bed_depth_mm);
  require_positive(*this, "bed_height_mm", bed_height_mm);
  UMBRELLA_REQUIRE(std::isfinite(bed_gap_mm) && bed_gap_mm >= 0, field(*this, "bed_gap_mm"),
                   ": must be >= 0 (got ", bed_gap_mm, ")");
  require_positive(*this, "materials.arm.density_kg_m3", arm_material.density_kg_m3);
  require_positive(*this, "materials.plate.density_kg_m3", plate_material.density_kg_m3);
  require_positive(*this, "materials.spacer.density_kg_m3", spacer_material.density_kg_m3);
  if (process == Process::Cnc) {
    UMBRELLA_REQUIRE(arm_thickness_mm > 0, field(*this, "arm_thickness_mm"),
                     ": a CNC profile must state the arm sheet thickness");
    require_positive(*this, "tool.diameter_mm", tool.diameter_mm);
    require_positive(*this, "tool.step_down_mm", tool.step_down_mm);
    UMBRELLA_REQUIRE(tool.stepover_fraction > 0 && tool.stepover_fraction <= 1,
                     field(*this, "tool.stepover_fraction"), ": must be in (0, 1] (got ",
                     tool.stepover_fraction, ")");
    require_positive(*this, "tool.feed_mm_min", tool.feed_mm_min);
    require_positive(*this, "tool.plunge_mm_min", tool.plunge_mm_min);
    require_positive(*this, "tool.spindle_rpm", tool.spindle_rpm);
    if (tabs.enabled) {
      UMBRELLA_REQUIRE(tabs.count >= 1, field(*this, "tabs.count"), ": must be >= 1 (got ", tabs.count, ")");
      require_positive(*this, "tabs.width_mm", tabs.width_mm);
      require_positive(*this, "tabs.height_mm", tabs.height_mm);
      UMBRELLA_REQUIRE(tabs.height_mm < std::min(plate_thickness_mm, arm_thickness_mm),
                       field(*this, "tabs.height_mm"), ": must be less than the thinnest sheet (got ",
                       tabs.height_mm, ")");
    }
    UMBRELLA_REQUIRE(gcode.safe_z_mm > 0 && gcode.safe_z_mm <= 100, field(*this, "gcode.safe_z_mm"),
                     ": must be in (0, 100] mm above the stock (got ", gcode.safe_z_mm, ")");
    UMBRELLA_REQUIRE(gcode.breakthrough_mm >= 0 && gcode.breakthrough_mm <= 1,
                     field(*this, "gcode.breakthrough_mm"), ": must be in [0, 1] mm (got ",
                     gcode.breakthrough_mm, ")");
    UMBRELLA_REQUIRE(gcode.spindle_dwell_s >= 0 && gcode.spindle_dwell_s <= 60,
                     field(*this, "gcode.spindle_dwell_s"), ": must be in [0, 60] s (got ",
                     gcode.spindle_dwell_s, ")");
  } else {
    // A one-piece print has no stock sheet to orient on.
    UMBRELLA_REQUIRE(grain.arm == GrainDirection::Any, field(*this, "grain.arm"),
                     ": only CNC profiles orient parts on stock sheets (got \"", to_string(grain.arm), "\")");
    UMBRELLA_REQUIRE(grain.plate == GrainDirection::Any, field(*this, "grain.plate"),
                     ": only CNC profiles orient parts on stock sheets (got \"", to_string(grain.plate),
                     "\")");
    require_positive(*this, "rules.min_wall_mm", rules.min_wall_mm);
    require_positive(*this, "rules.hinge_min_mm", rules.hinge_min_mm);
    UMBRELLA_REQUIRE(rules.hinge_max_mm >= rules.hinge_min_mm, field(*this, "rules.hinge_max_mm"),
                     ": must be >= rules.hinge_min_mm");
    require_positive(*this, "rules.clearance_min_mm", rules.clearance_min_mm);
    UMBRELLA_REQUIRE(rules.clearance_max_mm >= rules.clearance_min_mm, field(*this, "rules.clearance_max_mm"),
                     ": must be >= rules.clearance_min_mm");
    UMBRELLA_REQUIRE(std::isfinite(rules.tolerance_mm) && rules.tolerance_mm >= 0,
                     field(*this, "rules.tolerance_mm"), ": must be >= 0");
  }
  mesh.validate();
}

double ProcessProfile::arm_thickness(const core::Design& d) const {
  return arm_thickness_mm > 0 ? arm_thickness_mm : d.params.thickness;
}

void ProcessProfile::validate_for(const core::Design& d) const {
  validate();
  const double t = arm_thickness(d);
  double min_w = 1e300;
  for (std::size_t i = 0; i < d.segments.size(); ++i) {
    const auto& s = d.segments[i];
    if (s.kind != core::SegmentKind::Arm) continue;
    min_w = std::min(min_w, s.width);
    if (arm_thickness_mm > 0)
      UMBRELLA_REQUIRE(std::abs(s.thickness - arm_thickness_mm) < 1e-6, field(*this, "arm_thickness_mm"),
                       ": ", arm_thickness_mm, " mm sheet, but the design's arm segment ", i, " is ",
                       s.thickness, " mm thick");
  }
  UMBRELLA_REQUIRE(hinge_thickness_mm < t, field(*this, "hinge_thickness_mm"), ": flexure (",
                   hinge_thickness_mm, " mm) must be thinner than the arm (", t, " mm)");
  // The clip window in a beam is w − 2·slot_wall (+ fit) wide and plate
  // thickness (+ fit) high.
  const double window = min_w - 2.0 * slot_wall_mm + slot_fit_mm;
  UMBRELLA_REQUIRE(window > 0.5, field(*this, "slot_wall_mm"), ": ", slot_wall_mm,
                   " mm walls leave no clip window in a ", min_w, " mm wide arm");
  if (process == Process::Cnc) {
    const double slot = std::min(window, plate_thickness_mm + slot_fit_mm);
    UMBRELLA_REQUIRE(tool.diameter_mm <= slot, field(*this, "tool.diameter_mm"), ": tool (", tool.diameter_mm,
                     " mm) is wider than the narrowest slot (", slot, " mm)");
  }
}

ProcessProfile load_profile(const std::string& name_or_path) {
  namespace fs = std::filesystem;
  std::string path = name_or_path;
  const bool looks_like_path =
      name_or_path.find('/') != std::string::npos ||
      (name_or_path.size() > 5 && name_or_path.substr(name_or_path.size() - 5) == ".json");
  if (!looks_like_path) {
    path = (fs::path(builtin_profile_dir()) / (name_or_path + ".json")).string();
    UMBRELLA_REQUIRE(fs::exists(path), "--process: unknown profile '", name_or_path,
                     "' (shipped: sls-pa12, cnc-pp-pmma; or give a FILE.json)");
  }
  UMBRELLA_REQUIRE(fs::exists(path), "--process: profile file ", path, " does not exist");
  const json j = io::read_json(path);
  return profile_from_json(j, fs::path(path).filename().string());
}

json profile_to_json(const ProcessProfile& p) {
  auto mat = [](const MaterialSpec& m) {
    return json{{"name", m.name}, {"color", m.color}, {"density_kg_m3", m.density_kg_m3}};
  };
  return json{
      {"format", "umbrella-fab/process-profile"},
      {"version", 1},
      {"name", p.name},
      {"process", to_string(p.process)},
      {"units", "mm"},
      {"plate_thickness_mm", p.plate_thickness_mm},
      {"arm_thickness_mm", p.arm_thickness_mm},
      {"hinge_thickness_mm", p.hinge_thickness_mm},
      {"x_hinge_length_mm", p.x_hinge_length_mm},
      {"t_hinge_length_mm", p.t_hinge_length_mm},
      {"t_hinge_pockets", p.t_hinge_pockets},
      {"clearance_mm", p.clearance_mm},
      {"slot_wall_mm", p.slot_wall_mm},
      {"slot_fit_mm", p.slot_fit_mm},
      {"spacer_width_mm", p.spacer_width_mm},
      {"spacer_socket_depth_mm", p.spacer_socket_depth_mm},
      {"spacer_socket_clearance_mm", p.spacer_socket_clearance_mm},
      {"sheet_width_mm", p.sheet_width_mm},
      {"sheet_height_mm", p.sheet_height_mm},
      {"part_spacing_mm", p.part_spacing_mm},
      {"bed_width_mm", p.bed_width_mm},
      {"bed_depth_mm", p.bed_depth_mm},
      {"bed_height_mm", p.bed_height_mm},
      {"bed_gap_mm", p.bed_gap_mm},
      {"dogbones", p.dogbones},
      {"materials",
       {{"arm", mat(p.arm_material)}, {"plate", mat(p.plate_material)}, {"spacer", mat(p.spacer_material)}}},
      {"tool",
       {{"diameter_mm", p.tool.diameter_mm},
        {"step_down_mm", p.tool.step_down_mm},
        {"stepover_fraction", p.tool.stepover_fraction},
        {"feed_mm_min", p.tool.feed_mm_min},
        {"plunge_mm_min", p.tool.plunge_mm_min},
        {"spindle_rpm", p.tool.spindle_rpm}}},
      {"tabs",
       {{"enabled", p.tabs.enabled},
        {"count", p.tabs.count},
        {"width_mm", p.tabs.width_mm},
        {"height_mm", p.tabs.height_mm}}},
      {"gcode",
       {{"safe_z_mm", p.gcode.safe_z_mm},
        {"breakthrough_mm", p.gcode.breakthrough_mm},
        {"spindle_dwell_s", p.gcode.spindle_dwell_s}}},
      {"grain", {{"arm", to_string(p.grain.arm)}, {"plate", to_string(p.grain.plate)}}},
      {"rules",
       {{"min_wall_mm", p.rules.min_wall_mm},
        {"hinge_min_mm", p.rules.hinge_min_mm},
        {"hinge_max_mm", p.rules.hinge_max_mm},
        {"clearance_min_mm", p.rules.clearance_min_mm},
        {"clearance_max_mm", p.rules.clearance_max_mm},
        {"tolerance_mm", p.rules.tolerance_mm}}},
      {"mesh",
       {{"linear_deflection_mm", p.mesh.linear_deflection_mm},
        {"angular_deflection_rad", p.mesh.angular_deflection_rad}}}};
}

}  // namespace umbrella::fab
