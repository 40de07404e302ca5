// validate/motion.json (see motion_document.hpp).
#include "motion_document.hpp"

#include <cmath>
#include <cstring>

#include "umbrella/core/error.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/raster.hpp"

namespace umbrella::cli {
using json = nlohmann::json;

namespace {

constexpr const char* kFormat = "umbrella-fab/motion";

std::size_t vertex_count(const Pose& p) {
  std::size_t n = 0;
  for (const auto& s : p.segments) n += s.size();
  return n;
}

// Every vertex (segments in order), then every joint, as float32 x, y, z.
std::string pack(const Pose& p) {
  std::vector<float> f;
  f.reserve(3 * (vertex_count(p) + p.joints.size()));
  auto put = [&f](const core::Vec3& v) {
    for (int k = 0; k < 3; ++k) f.push_back(static_cast<float>(v[k]));
  };
  for (const auto& s : p.segments)
    for (const auto& v : s) put(v);
  for (const auto& v : p.joints) put(v);
  std::string bytes(f.size() * sizeof(float), '\0');
  std::memcpy(bytes.data(), f.data(), bytes.size());  // little-endian on every supported machine
  return io::base64(bytes);
}

Pose unpack(const std::string& b64, const std::vector<int>& segment_vertices, int joints,
            const std::string& where) {
  const std::string bytes = io::base64_decode(b64);
  std::size_t n = joints;
  for (int c : segment_vertices) n += c;
  UMBRELLA_REQUIRE(bytes.size() == 12 * n, where, ": ", bytes.size(), " bytes, expected ", 12 * n);
  std::vector<float> f(3 * n);
  std::memcpy(f.data(), bytes.data(), bytes.size());
  for (float x : f) UMBRELLA_REQUIRE(std::isfinite(x), where, ": a coordinate is not finite");
  Pose p;
  std::size_t at = 0;
  auto get = [&] {
    const core::Vec3 v(f[at], f[at + 1], f[at + 2]);
    at += 3;
    return v;
  };
  for (int c : segment_vertices) {
    p.segments.emplace_back();
    for (int i = 0; i < c; ++i) p.segments.back().push_back(get());
  }
  for (int j = 0; j < joints; ++j) p.joints.push_back(get());
  return p;
}

}  // namespace

Pose pose_of(const simulate::Model& m) {
  const simulate::RodGeometry g = m.rod_geometry();
  const double L = m.length_scale();
  Pose p;
  for (const auto& seg : g.vertices) {
    p.segments.emplace_back();
    for (const auto& v : seg) p.segments.back().push_back(L * v);
  }
  for (std::size_t j = 0; j < m.joints().size(); ++j)
    p.joints.push_back(L * m.joint_position(static_cast<int>(j)));
  return p;
}

Pose mode_shape(simulate::Model& m, const Eigen::VectorXd& v) {
  UMBRELLA_ASSERT(v.size() == m.num_dofs());
  const Eigen::VectorXd x0 = m.x();
  const double vmax = v.cwiseAbs().maxCoeff();
  UMBRELLA_REQUIRE(vmax > 0, "a stiffness mode is zero");
  // A step of 1e-5 model units (about 0.01 mm on a 1 m structure): small enough to be linear,
  // large enough for float rounding to stay far below it.
  const double h = 1e-5 / vmax;
  m.set_x(x0 + h * v);
  const Pose plus = pose_of(m);
  m.set_x(x0 - h * v);
  const Pose minus = pose_of(m);
  m.set_x(x0);
  Pose d = plus;
  double largest = 0;
  for (std::size_t s = 0; s < d.segments.size(); ++s)
    for (std::size_t i = 0; i < d.segments[s].size(); ++i) {
      d.segments[s][i] = (plus.segments[s][i] - minus.segments[s][i]) / (2 * h);
      largest = std::max(largest, d.segments[s][i].norm());
    }
  for (std::size_t j = 0; j < d.joints.size(); ++j) {
    d.joints[j] = (plus.joints[j] - minus.joints[j]) / (2 * h);
    largest = std::max(largest, d.joints[j].norm());
  }
  UMBRELLA_REQUIRE(largest > 0, "a stiffness mode moves no rod vertex");
  for (auto& s : d.segments)
    for (auto& p : s) p /= largest;
  for (auto& p : d.joints) p /= largest;
  return d;
}

json motion_to_json(simulate::Model& m, const simulate::DeploymentPath& path,
                    const simulate::StiffnessModes& modes) {
  const Pose now = pose_of(m);
  json counts = json::array();
  for (const auto& s : now.segments) counts.push_back(s.size());
  json doc = {{"format", kFormat},
              {"version", 1},
              {"units", "mm"},
              {"note",
               "rod centrelines (every vertex of every segment, segments in design order) then every joint, "
               "as little-endian float32 x,y,z in base64; path: positions in mm; modes: displacement shapes "
               "scaled to a largest vertex motion of 1 (no unit)"},
              {"segment_vertices", counts},
              {"joints", now.joints.size()},
              {"path", json::array()},
              {"modes", json::array()}};
  const simulate::Model deployed = m;
  for (const auto& s : path.samples) {
    m.set_state(s.state);
    doc["path"].push_back(
        {{"deployment_fraction", 1 - s.lambda}, {"converged", s.converged}, {"positions", pack(pose_of(m))}});
  }
  m = deployed;
  for (std::size_t i = 0; i < modes.vectors.size(); ++i) {
    if (i < modes.rigid.size() && modes.rigid[i]) continue;
    doc["modes"].push_back({{"index", i},
                            {"eigenvalue", modes.eigenvalues.at(i)},
                            {"shape", pack(mode_shape(m, modes.vectors[i]))}});
  }
  return doc;
}

Motion read_motion(const std::string& file) {
  try {
    return motion_from_json(io::read_json(file), file);
  } catch (const json::exception& e) {  // a missing key or a wrong type
    throw InvalidInput(str_cat(file, ": ", e.what()));
  }
}

Motion motion_from_json(const json& j, const std::string& file) {
  UMBRELLA_REQUIRE(j.value("format", std::string()) == kFormat, file, ": format is not \"", kFormat, "\"");
  UMBRELLA_REQUIRE(j.value("units", std::string()) == "mm", file, ": units must be \"mm\"");
  std::vector<int> counts;
  for (const auto& c : j.at("segment_vertices")) {
    counts.push_back(c.get<int>());
    UMBRELLA_REQUIRE(counts.back() >= 2, file, ": segment_vertices: a segment has fewer than 2 vertices");
  }
  const int joints = j.at("joints").get<int>();
  UMBRELLA_REQUIRE(joints >= 0, file, ": joints must be >= 0");
  Motion mo;
  for (std::size_t i = 0; i < j.at("path").size(); ++i) {
    const json& s = j["path"][i];
    const std::string where = file + ": path[" + std::to_string(i) + "].positions";
    mo.path.push_back({s.at("deployment_fraction").get<double>(), s.at("converged").get<bool>(),
                       unpack(s.at("positions").get<std::string>(), counts, joints, where)});
  }
  for (std::size_t i = 0; i < j.at("modes").size(); ++i) {
    const json& s = j["modes"][i];
    const std::string where = file + ": modes[" + std::to_string(i) + "].shape";
    mo.modes.push_back({s.at("index").get<int>(), s.at("eigenvalue").get<double>(),
                        unpack(s.at("shape").get<std::string>(), counts, joints, where)});
  }
  return mo;
}

}  // namespace umbrella::cli
