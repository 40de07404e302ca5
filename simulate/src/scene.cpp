#include "umbrella/simulate/scene.hpp"

#include <cmath>
#include <initializer_list>

#include "umbrella/core/error.hpp"
#include "umbrella/core/json_text.hpp"

namespace umbrella::simulate {
using nlohmann::json;

namespace {

[[noreturn]] void bad(const std::string& where, const std::string& what) {
  throw InvalidInput(str_cat(where, ": ", what));
}

const char* type_name(const json& j) {
  return j.type_name();
}

/// Rejects keys outside `known` so that a misspelt setting is never silently ignored.
void check_keys(const json& j, const std::string& where, std::initializer_list<const char*> known) {
  if (!j.is_object()) bad(where, str_cat("expected an object, got ", type_name(j)));
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (ok) continue;
    std::string list;
    for (const char* k : known) list += std::string(list.empty() ? "" : ", ") + k;
    bad(where + "." + it.key(), str_cat("unknown key (known keys: ", list, ")"));
  }
}

double number(const json& j, const std::string& where, double lo, double hi, bool lo_open = false) {
  if (!j.is_number()) bad(where, str_cat("expected a number, got ", type_name(j)));
  const double v = j.get<double>();
  if (!std::isfinite(v)) bad(where, "not a finite number");
  const bool below = lo_open ? v <= lo : v < lo;
  if (below || v > hi) bad(where, str_cat("must lie in ", lo_open ? "(" : "[", lo, ", ", hi, "], got ", v));
  return v;
}

int integer(const json& j, const std::string& where, int lo, int hi) {
  if (!j.is_number_integer()) bad(where, str_cat("expected an integer, got ", j.dump()));
  const auto v = j.get<long long>();
  if (v < lo || v > hi) bad(where, str_cat("must lie in [", lo, ", ", hi, "], got ", v));
  return static_cast<int>(v);
}

bool boolean(const json& j, const std::string& where) {
  if (!j.is_boolean()) bad(where, str_cat("expected true or false, got ", j.dump()));
  return j.get<bool>();
}

constexpr int kMaxIndex = 100000000;

std::vector<int> index_list(const json& j, const std::string& where, const char* what) {
  std::vector<int> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const int v = integer(j[i], str_cat(where, "[", i, "]"), 0, kMaxIndex);
    for (int w : out)
      if (w == v) bad(str_cat(where, "[", i, "]"), str_cat(what, " ", v, " is listed twice"));
    out.push_back(v);
  }
  return out;
}

void parse_actuated(const json& j, const std::string& where, DeploymentOptions& o) {
  if (j.is_string()) {
    if (j.get<std::string>() != "all")
      bad(where, str_cat("expected \"all\" or a list of umbrella indices, got ", j.dump()));
    o.actuated.clear();
    return;
  }
  if (!j.is_array())
    bad(where, str_cat("expected \"all\" or a list of umbrella indices, got ", type_name(j)));
  if (j.empty())
    bad(where, "the list is empty: an umbrella mesh without actuators does not deploy (use \"all\")");
  o.actuated = index_list(j, where, "umbrella");
}

void parse_attraction(const json& j, const std::string& where, DeploymentOptions& o) {
  if (j.is_number()) {
    o.attraction = number(j, where, 0, 1e6);
    return;
  }
  check_keys(j, where, {"weight", "rest_share"});
  if (j.contains("weight")) o.attraction = number(j["weight"], where + ".weight", 0, 1e6);
  if (j.contains("rest_share"))
    o.attraction_rest_share = number(j["rest_share"], where + ".rest_share", 0, 1);
}

void parse_pin(const json& j, const std::string& where, DeploymentOptions& o) {
  const std::string expected = "expected \"none\", \"central\" or a list of joint indices (and \"central\")";
  o.pin = false;
  o.pinned_joints.clear();
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    if (s == "central")
      o.pin = true;
    else if (s != "none")
      bad(where, str_cat(expected, ", got ", j.dump()));
    return;
  }
  if (!j.is_array()) bad(where, str_cat(expected, ", got ", type_name(j)));
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string wi = str_cat(where, "[", i, "]");
    if (j[i].is_string()) {
      if (j[i].get<std::string>() != "central" || o.pin)
        bad(wi, str_cat("expected a joint index or \"central\" (once), got ", j[i].dump()));
      o.pin = true;
      continue;
    }
    const int v = integer(j[i], wi, 0, kMaxIndex);
    for (int w : o.pinned_joints)
      if (w == v) bad(wi, str_cat("joint ", v, " is listed twice"));
    o.pinned_joints.push_back(v);
  }
}

void parse_gravity(const json& j, const std::string& where, DeploymentOptions& o) {
  if (j.is_boolean()) {
    o.gravity = j.get<bool>();
    return;
  }
  check_keys(j, where, {"enabled", "density", "direction", "acceleration"});
  o.gravity = j.contains("enabled") ? boolean(j["enabled"], where + ".enabled") : true;
  // 22 600 kg/m³ is osmium, the densest material there is.
  if (j.contains("density")) o.gravity_density = number(j["density"], where + ".density", 0, 23000);
  if (j.contains("acceleration"))
    o.gravity_acceleration = number(j["acceleration"], where + ".acceleration", 0, 1000, true);
  if (j.contains("direction")) {
    const json& d = j["direction"];
    if (!d.is_array() || d.size() != 3) bad(where + ".direction", "expected 3 numbers");
    Vec3 v;
    for (int k = 0; k < 3; ++k) v[k] = number(d[k], str_cat(where, ".direction[", k, "]"), -1e9, 1e9);
    if (!(v.norm() > 0)) bad(where + ".direction", "must not be the zero vector");
    o.gravity_direction = v.normalized();
  }
}

// s / t: a separation below one thickness would push the plates into each other.
constexpr double kMinFactor = 1.0, kMaxFactor = 100.0;

void parse_separation(const json& j, const std::string& where, DeploymentOptions& o) {
  if (j.is_number()) {
    o.spacing_factor = number(j, where, kMinFactor, kMaxFactor);
    return;
  }
  check_keys(j, where, {"factor", "per_umbrella"});
  if (j.contains("factor")) {
    const json& f = j["factor"];
    if (f.is_string() && f.get<std::string>() == "design")
      o.spacing_factor = 0;
    else
      o.spacing_factor = number(f, where + ".factor", kMinFactor, kMaxFactor);
  }
  if (j.contains("per_umbrella")) {
    const json& list = j["per_umbrella"];
    const std::string w = where + ".per_umbrella";
    if (!list.is_array())
      bad(w, str_cat("expected a list of {\"umbrella\": index, \"factor\": s/t}, got ", type_name(list)));
    o.umbrella_spacing_factors.clear();
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string wi = str_cat(w, "[", i, "]");
      check_keys(list[i], wi, {"umbrella", "factor"});
      if (!list[i].contains("umbrella")) bad(wi, "missing key \"umbrella\"");
      if (!list[i].contains("factor")) bad(wi, "missing key \"factor\"");
      const int u = integer(list[i]["umbrella"], wi + ".umbrella", 0, kMaxIndex);
      for (const auto& [v, f] : o.umbrella_spacing_factors)
        if (v == u) bad(wi + ".umbrella", str_cat("umbrella ", u, " is listed twice"));
      o.umbrella_spacing_factors.emplace_back(
          u, number(list[i]["factor"], wi + ".factor", kMinFactor, kMaxFactor));
    }
  }
}

/// A string that must be `first` (true) or `second` (false); anything else is an error naming
/// the field.
bool one_of_two(const json& j, const std::string& where, const char* first, const char* second) {
  const std::string s = j.is_string() ? j.get<std::string>() : "";
  if (s == first) return true;
  if (s != second) bad(where, str_cat("expected \"", first, "\" or \"", second, "\", got ", j.dump()));
  return false;
}

void parse_solver(const json& j, const std::string& where, DeploymentOptions& o) {
  check_keys(j, where,
             {"tolerance", "max_iterations", "energy_limit", "mode", "steps", "weights", "subdivisions",
              "final_check", "hessian_metric", "preset", "round_tolerance", "nonmonotone_window"});
  // The preset first: the explicit keys of the same block refine it.
  if (j.contains("preset") && !one_of_two(j["preset"], where + ".preset", "authors", "fast"))
    use_fast_continuation(o);
  if (j.contains("round_tolerance"))
    o.round_tolerance = number(j["round_tolerance"], where + ".round_tolerance", 0, 0.5);
  if (j.contains("nonmonotone_window"))
    o.newton.nonmonotone_window = integer(j["nonmonotone_window"], where + ".nonmonotone_window", 1, 100);
  if (j.contains("tolerance"))
    o.newton.gradient_tolerance = number(j["tolerance"], where + ".tolerance", 0, 1, true);
  if (j.contains("max_iterations"))
    o.newton.max_iterations = integer(j["max_iterations"], where + ".max_iterations", 1, 100000);
  if (j.contains("energy_limit"))
    o.newton.energy_increase_limit = number(j["energy_limit"], where + ".energy_limit", 1, 1e6, true);
  if (j.contains("mode"))
    o.mode = one_of_two(j["mode"], where + ".mode", "direct", "staged") ? DeploymentMode::Direct
                                                                        : DeploymentMode::Staged;
  if (j.contains("hessian_metric"))
    o.newton.metric = one_of_two(j["hessian_metric"], where + ".hessian_metric", "full", "lumped")
                          ? HessianMetric::Full
                          : HessianMetric::Lumped;
  if (j.contains("steps")) o.staged_steps = integer(j["steps"], where + ".steps", 1, 1000);
  if (j.contains("weights")) {
    const json& w = j["weights"];
    if (!w.is_array() || w.empty()) bad(where + ".weights", "expected a non-empty list of actuator weights");
    o.weights.clear();
    for (std::size_t i = 0; i < w.size(); ++i)
      o.weights.push_back(number(w[i], str_cat(where, ".weights[", i, "]"), 0, 1e6, true));
  }
  if (j.contains("subdivisions"))
    o.model.edges_per_segment = integer(j["subdivisions"], where + ".subdivisions", 5, 200);
  if (j.contains("final_check")) o.final_check = boolean(j["final_check"], where + ".final_check");
}

}  // namespace

Scene scene_from_json(const json& j, const DeploymentOptions& base) {
  const std::string where = "scene";
  check_keys(j, where,
             {"format", "version", "name", "description", "actuated", "attraction", "pin", "gravity",
              "barrier", "separation", "solver"});
  if (!j.contains("format") || !j["format"].is_string() || j["format"].get<std::string>() != Scene::kFormat)
    bad(where + ".format", str_cat("expected \"", Scene::kFormat, "\" (not a scene file?)"));
  if (!j.contains("version")) bad(where, "missing key \"version\"");
  if (integer(j["version"], where + ".version", 0, kMaxIndex) != Scene::kVersion)
    bad(where + ".version",
        str_cat("version ", j["version"].dump(), " is not supported (expected ", Scene::kVersion, ")"));
  Scene s;
  s.options = base;
  for (const char* k : {"name", "description"})
    if (j.contains(k)) {
      if (!j[k].is_string()) bad(where + "." + k, "expected a string");
      (std::string(k) == "name" ? s.name : s.description) = j[k].get<std::string>();
    }
  DeploymentOptions& o = s.options;
  if (j.contains("actuated")) parse_actuated(j["actuated"], where + ".actuated", o);
  if (j.contains("attraction")) parse_attraction(j["attraction"], where + ".attraction", o);
  if (j.contains("pin")) parse_pin(j["pin"], where + ".pin", o);
  if (j.contains("gravity")) parse_gravity(j["gravity"], where + ".gravity", o);
  if (j.contains("barrier")) o.barrier = boolean(j["barrier"], where + ".barrier");
  if (j.contains("separation")) parse_separation(j["separation"], where + ".separation", o);
  if (j.contains("solver")) parse_solver(j["solver"], where + ".solver", o);
  try {
    o.validate();
  } catch (const InvalidInput& e) {
    bad(where, e.what());
  }
  return s;
}

Scene read_scene(const std::string& path, const DeploymentOptions& base) {
  const json j = core::read_json_file(path);
  try {
    return scene_from_json(j, base);
  } catch (const InvalidInput& e) {
    throw InvalidInput(str_cat(path, ": ", e.what()));
  }
}

json scene_to_json(const Scene& s) {
  const DeploymentOptions& o = s.options;
  json j = {{"format", Scene::kFormat}, {"version", Scene::kVersion}};
  if (!s.name.empty()) j["name"] = s.name;
  if (!s.description.empty()) j["description"] = s.description;
  j["actuated"] = o.actuated.empty() ? json("all") : json(o.actuated);
  j["attraction"] = {{"weight", o.attraction}, {"rest_share", o.attraction_rest_share}};
  if (o.pinned_joints.empty()) {
    j["pin"] = o.pin ? "central" : "none";
  } else {
    json p = json::array();
    if (o.pin) p.push_back("central");
    for (int v : o.pinned_joints) p.push_back(v);
    j["pin"] = p;
  }
  json g = {{"enabled", o.gravity},
            {"direction",
             {o.gravity_direction.x() + 0.0, o.gravity_direction.y() + 0.0, o.gravity_direction.z() + 0.0}},
            {"acceleration", o.gravity_acceleration}};
  if (o.gravity_density) g["density"] = *o.gravity_density;
  j["gravity"] = g;
  j["barrier"] = o.barrier;
  json per = json::array();
  for (const auto& [u, f] : o.umbrella_spacing_factors) per.push_back({{"umbrella", u}, {"factor", f}});
  j["separation"] = {{"factor", o.spacing_factor > 0 ? json(o.spacing_factor) : json("design")},
                     {"per_umbrella", per}};
  j["solver"] = {{"tolerance", o.newton.gradient_tolerance},
                 {"max_iterations", o.newton.max_iterations},
                 {"energy_limit", o.newton.energy_increase_limit},
                 {"mode", o.mode == DeploymentMode::Staged ? "staged" : "direct"},
                 {"steps", o.staged_steps},
                 {"weights", o.weights},
                 {"subdivisions", o.model.edges_per_segment},
                 {"final_check", o.final_check},
                 {"round_tolerance", o.round_tolerance},
                 {"nonmonotone_window", o.newton.nonmonotone_window},
                 {"hessian_metric", o.newton.metric == HessianMetric::Full ? "full" : "lumped"}};
  return j;
}

}  // namespace umbrella::simulate
