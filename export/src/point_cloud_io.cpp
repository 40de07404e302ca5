#include "umbrella/io/point_cloud_io.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <unordered_map>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"

namespace umbrella::io {
namespace {

std::string file_name(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

std::string read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(str_cat("cannot open scan file ", path));
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  std::string bytes(size, '\0');
  if (size > 0) in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (!in) throw IoError(str_cat("error while reading ", path));
  return bytes;
}

// ---------------------------------------------------------------------------------------------
// PLY
enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

int type_size(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8:
      return 1;
    case PlyType::Int16:
    case PlyType::UInt16:
      return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32:
      return 4;
    case PlyType::Float64:
      return 8;
  }
  return 0;
}

bool parse_type(const std::string& s, PlyType& t) {
  static const std::unordered_map<std::string, PlyType> kTypes = {
      {"char", PlyType::Int8},      {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
      {"uint8", PlyType::UInt8},    {"short", PlyType::Int16},     {"int16", PlyType::Int16},
      {"ushort", PlyType::UInt16},  {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
      {"int32", PlyType::Int32},    {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32},  {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64}};
  const auto it = kTypes.find(s);
  if (it == kTypes.end()) return false;
  t = it->second;
  return true;
}

// Little-endian decode (x86 and ARM hosts are little-endian; memcpy avoids aliasing issues).
double decode(const char* p, PlyType t) {
  switch (t) {
    case PlyType::Int8:
      return static_cast<double>(*reinterpret_cast<const std::int8_t*>(p));
    case PlyType::UInt8:
      return static_cast<double>(*reinterpret_cast<const std::uint8_t*>(p));
    case PlyType::Int16: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case PlyType::UInt16: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case PlyType::Int32: {
      std::int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case PlyType::UInt32: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case PlyType::Float32: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case PlyType::Float64: {
      double v;
      std::memcpy(&v, p, 8);
      return v;
    }
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32;
  bool is_list = false;
  PlyType count_type = PlyType::UInt8;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  bool binary = false;
  std::vector<PlyElement> elements;
  std::vector<std::string> comments;
  std::size_t body_offset = 0;
};

PlyHeader parse_ply_header(const std::string& bytes, const std::string& path) {
  const std::string name = file_name(path);
  UMBRELLA_REQUIRE(
      bytes.size() >= 4 && bytes.compare(0, 3, "ply") == 0 && (bytes[3] == '\n' || bytes[3] == '\r'), name,
      ": not a PLY file (missing 'ply' magic line)");
  const std::size_t end = bytes.find("end_header");
  UMBRELLA_REQUIRE(end != std::string::npos, name, ": PLY header has no end_header line");
  std::size_t body = bytes.find('\n', end);
  UMBRELLA_REQUIRE(body != std::string::npos, name, ": PLY header is not terminated by a newline");
  PlyHeader h;
  h.body_offset = body + 1;
  std::istringstream header(bytes.substr(0, end));
  std::string line;
  bool have_format = false;
  while (std::getline(header, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "format") {
      std::string fmt;
      ls >> fmt;
      if (fmt == "ascii") {
        h.binary = false;
      } else if (fmt == "binary_little_endian") {
        h.binary = true;
      } else {
        throw InvalidInput(str_cat(name, ": unsupported PLY format '", fmt,
                                   "' (ascii and binary_little_endian are supported)"));
      }
      have_format = true;
    } else if (key == "comment" || key == "obj_info") {
      h.comments.push_back(line.size() > key.size() + 1 ? line.substr(key.size() + 1) : "");
    } else if (key == "element") {
      PlyElement e;
      long long count = -1;
      ls >> e.name >> count;
      UMBRELLA_REQUIRE(!ls.fail() && count >= 0, name, ": malformed PLY element line '", line, "'");
      e.count = static_cast<std::size_t>(count);
      h.elements.push_back(e);
    } else if (key == "property") {
      UMBRELLA_REQUIRE(!h.elements.empty(), name, ": PLY property before any element");
      PlyProperty p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        UMBRELLA_REQUIRE(parse_type(ct, p.count_type) && parse_type(it, p.type), name,
                         ": unknown PLY list types in '", line, "'");
        p.is_list = true;
      } else {
        ls >> p.name;
        UMBRELLA_REQUIRE(parse_type(t, p.type), name, ": unknown PLY property type '", t, "'");
      }
      h.elements.back().properties.push_back(p);
    }
  }
  UMBRELLA_REQUIRE(have_format, name, ": PLY header has no format line");
  return h;
}

// Index of the named property in an element, or -1.
int property_index(const PlyElement& e, const std::string& n) {
  for (std::size_t i = 0; i < e.properties.size(); ++i)
    if (e.properties[i].name == n) return static_cast<int>(i);
  return -1;
}

/// Streams the body of a PLY file element by element. For each element `on_row(element, values,
/// lists)` receives the scalar values (NaN slot for list properties) and the list contents.
class PlyBodyReader {
 public:
  PlyBodyReader(const std::string& bytes, const PlyHeader& h, std::string name)
      : bytes_(bytes), h_(h), pos_(h.body_offset), name_(std::move(name)) {}

  template <typename OnRow>
  void read_element(const PlyElement& e, OnRow&& on_row) {
    std::vector<double> values(e.properties.size());
    std::vector<int> list;
    for (std::size_t r = 0; r < e.count; ++r) {
      list.clear();
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        if (p.is_list) {
          const auto n = static_cast<long long>(next(p.count_type, e, r));
          UMBRELLA_REQUIRE(n >= 0 && n < 1000000, name_, ": bad list length in ", e.name, " ", r);
          for (long long i = 0; i < n; ++i) list.push_back(static_cast<int>(next(p.type, e, r)));
          values[k] = std::nan("");
        } else {
          values[k] = next(p.type, e, r);
        }
      }
      on_row(r, values, list);
    }
  }

 private:
  double next(PlyType t, const PlyElement& e, std::size_t row) {
    if (h_.binary) {
      const int s = type_size(t);
      UMBRELLA_REQUIRE(pos_ + static_cast<std::size_t>(s) <= bytes_.size(), name_, ": file ends inside ",
                       e.name, " ", row, " of ", e.count, " (truncated PLY)");
      const double v = decode(bytes_.data() + pos_, t);
      pos_ += static_cast<std::size_t>(s);
      return v;
    }
    while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_]))) ++pos_;
    UMBRELLA_REQUIRE(pos_ < bytes_.size(), name_, ": file ends inside ", e.name, " ", row, " of ", e.count,
                     " (truncated PLY)");
    const char* first = bytes_.data() + pos_;
    const char* last = bytes_.data() + bytes_.size();
    double v = 0;
    auto res = std::from_chars(first, last, v);
    if (res.ec == std::errc::result_out_of_range) {
      v = std::nan("");  // reported as non-finite by the caller
    } else if (res.ec != std::errc()) {
      // from_chars does not accept "-nan" spellings of every exporter; treat any nan/inf token as such.
      const char* tok_end = first;
      while (tok_end < last && !std::isspace(static_cast<unsigned char>(*tok_end))) ++tok_end;
      std::string tok(first, tok_end);
      std::transform(tok.begin(), tok.end(), tok.begin(), [](unsigned char c) { return std::tolower(c); });
      UMBRELLA_REQUIRE(tok.find("nan") != std::string::npos || tok.find("inf") != std::string::npos, name_,
                       ": cannot parse '", tok, "' as a number in ", e.name, " ", row);
      res.ptr = tok_end;
      v = std::nan("");
    }
    pos_ = static_cast<std::size_t>(res.ptr - bytes_.data());
    return v;
  }

  const std::string& bytes_;
  const PlyHeader& h_;
  std::size_t pos_;
  std::string name_;
};

void require_finite_points(const std::vector<core::Vec3>& pts, const std::string& name) {
  std::size_t bad = 0, first = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (!pts[i].allFinite()) {
      if (bad == 0) first = i;
      ++bad;
    }
  UMBRELLA_REQUIRE(bad == 0, name, ": ", bad, " of ", pts.size(),
                   " points have non-finite (NaN/Inf) coordinates (first: point ", first,
                   "); remove them from the scan before validating");
}

void add_polygon(const std::vector<int>& poly, std::size_t nv, const std::string& name, std::size_t face,
                 std::vector<std::array<int, 3>>& faces) {
  UMBRELLA_REQUIRE(poly.size() >= 3, name, ": face ", face, " has fewer than 3 vertices");
  for (int v : poly)
    UMBRELLA_REQUIRE(v >= 0 && static_cast<std::size_t>(v) < nv, name, ": face ", face, " refers to vertex ",
                     v, " (there are ", nv, ")");
  for (std::size_t k = 1; k + 1 < poly.size(); ++k) faces.push_back({poly[0], poly[k], poly[k + 1]});
}

PointCloud read_ply(const std::string& path) {
  const std::string name = file_name(path);
  const std::string bytes = read_whole_file(path);
  const PlyHeader h = parse_ply_header(bytes, path);
  PlyBodyReader body(bytes, h, name);
  PointCloud cloud;
  bool have_vertex = false;
  for (const PlyElement& e : h.elements) {
    if (e.name == "vertex") {
      have_vertex = true;
      const int ix = property_index(e, "x"), iy = property_index(e, "y"), iz = property_index(e, "z");
      UMBRELLA_REQUIRE(ix >= 0 && iy >= 0 && iz >= 0, name, ": PLY vertex element lacks x, y or z");
      const int nx = property_index(e, "nx"), ny = property_index(e, "ny"), nz = property_index(e, "nz");
      const bool normals = nx >= 0 && ny >= 0 && nz >= 0;
      cloud.points.resize(e.count);
      if (normals) cloud.normals.resize(e.count);
      body.read_element(e, [&](std::size_t r, const std::vector<double>& v, const std::vector<int>&) {
        cloud.points[r] = core::Vec3(v[ix], v[iy], v[iz]);
        if (normals) cloud.normals[r] = core::Vec3(v[nx], v[ny], v[nz]);
      });
    } else if (e.name == "face") {
      cloud.faces.reserve(e.count);
      const std::size_t nv = cloud.points.size();
      body.read_element(e, [&](std::size_t r, const std::vector<double>&, const std::vector<int>& list) {
        add_polygon(list, nv, name, r, cloud.faces);
      });
    } else {
      if (have_vertex) break;  // nothing we need follows (edges, materials, ...)
      body.read_element(e, [](std::size_t, const std::vector<double>&, const std::vector<int>&) {});
    }
  }
  UMBRELLA_REQUIRE(have_vertex, name, ": PLY file has no vertex element");
  return cloud;
}

// ---------------------------------------------------------------------------------------------
// OBJ
const char* skip_spaces(const char* p, const char* end) {
  while (p < end && (*p == ' ' || *p == '\t')) ++p;
  return p;
}

double parse_obj_number(const char*& p, const char* end, const std::string& name, std::size_t line) {
  p = skip_spaces(p, end);
  double v = 0;
  const auto res = std::from_chars(p, end, v);
  if (res.ec != std::errc()) {
    const char* q = p;
    while (q < end && !std::isspace(static_cast<unsigned char>(*q))) ++q;
    std::string tok(p, q);
    std::transform(tok.begin(), tok.end(), tok.begin(), [](unsigned char c) { return std::tolower(c); });
    UMBRELLA_REQUIRE(tok.find("nan") != std::string::npos || tok.find("inf") != std::string::npos, name,
                     ": line ", line, ": cannot parse '", tok, "' as a number");
    p = q;
    return std::nan("");
  }
  p = res.ptr;
  return v;
}

PointCloud read_obj(const std::string& path) {
  const std::string name = file_name(path);
  const std::string bytes = read_whole_file(path);
  PointCloud cloud;
  std::vector<std::vector<int>> polygons;
  std::vector<std::size_t> polygon_lines;
  const char* p = bytes.data();
  const char* end = p + bytes.size();
  std::size_t line = 0;
  while (p < end) {
    ++line;
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    if (!eol) eol = end;
    const char* q = skip_spaces(p, eol);
    if (eol - q >= 2 && q[0] == 'v' && (q[1] == ' ' || q[1] == '\t')) {
      q += 2;
      core::Vec3 v;
      for (int k = 0; k < 3; ++k) v[k] = parse_obj_number(q, eol, name, line);
      cloud.points.push_back(v);
    } else if (eol - q >= 2 && q[0] == 'f' && (q[1] == ' ' || q[1] == '\t')) {
      q += 2;
      std::vector<int> poly;
      while (true) {
        q = skip_spaces(q, eol);
        if (q >= eol || *q == '\r') break;
        long idx = 0;
        const auto res = std::from_chars(q, eol, idx);
        UMBRELLA_REQUIRE(res.ec == std::errc(), name, ": line ", line, ": malformed face");
        const long nv = static_cast<long>(cloud.points.size());
        poly.push_back(static_cast<int>(idx > 0 ? idx - 1 : nv + idx));  // negative: relative index
        q = res.ptr;
        while (q < eol && !std::isspace(static_cast<unsigned char>(*q))) ++q;  // skip /vt/vn
      }
      polygons.push_back(std::move(poly));
      polygon_lines.push_back(line);
    }
    p = eol + 1;
  }
  for (std::size_t f = 0; f < polygons.size(); ++f)
    add_polygon(polygons[f], cloud.points.size(), str_cat(name, " (line ", polygon_lines[f], ")"), f,
                cloud.faces);
  return cloud;
}

// ---------------------------------------------------------------------------------------------
// STL
struct Vec3fKey {
  std::size_t operator()(const std::array<float, 3>& a) const {
    std::uint32_t b[3];
    std::memcpy(b, a.data(), sizeof b);
    return (static_cast<std::size_t>(b[0]) * 73856093u) ^ (static_cast<std::size_t>(b[1]) * 19349663u) ^
           (static_cast<std::size_t>(b[2]) * 83492791u);
  }
};

PointCloud read_stl(const std::string& path) {
  const std::string name = file_name(path);
  const std::string bytes = read_whole_file(path);
  std::vector<std::array<float, 3>> corners;
  const bool maybe_binary = bytes.size() >= 84;
  std::uint32_t ntri = 0;
  if (maybe_binary) std::memcpy(&ntri, bytes.data() + 80, 4);
  const bool binary = maybe_binary && 84 + 50ull * ntri == bytes.size();
  if (binary) {
    corners.reserve(3ull * ntri);
    for (std::uint32_t t = 0; t < ntri; ++t) {
      const char* rec = bytes.data() + 84 + 50ull * t + 12;  // skip the facet normal
      for (int c = 0; c < 3; ++c) {
        std::array<float, 3> v;
        std::memcpy(v.data(), rec + 12 * c, 12);
        corners.push_back(v);
      }
    }
  } else {
    UMBRELLA_REQUIRE(
        bytes.compare(0, 5, "solid") == 0 || bytes.empty(), name,
        ": neither an ASCII STL (no 'solid') nor a binary STL (size does not match the triangle count)");
    std::istringstream in(bytes);
    std::string tok;
    while (in >> tok) {
      if (tok != "vertex") continue;
      std::string s[3];
      in >> s[0] >> s[1] >> s[2];
      std::array<float, 3> v;
      for (int k = 0; k < 3; ++k) {
        char* e = nullptr;
        v[k] = std::strtof(s[k].c_str(), &e);
        UMBRELLA_REQUIRE(e && *e == '\0', name, ": cannot parse vertex coordinate '", s[k], "'");
      }
      corners.push_back(v);
    }
    UMBRELLA_REQUIRE(corners.size() % 3 == 0, name, ": ASCII STL facet with other than 3 vertices");
  }
  // STL repeats every corner per facet: merge identical ones so each surface point counts once.
  PointCloud cloud;
  std::unordered_map<std::array<float, 3>, int, Vec3fKey> index;
  index.reserve(corners.size() / 2 + 1);
  std::vector<int> ids(corners.size());
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const auto [it, inserted] = index.emplace(corners[i], static_cast<int>(cloud.points.size()));
    if (inserted) cloud.points.emplace_back(corners[i][0], corners[i][1], corners[i][2]);
    ids[i] = it->second;
  }
  for (std::size_t t = 0; t + 2 < ids.size(); t += 3) cloud.faces.push_back({ids[t], ids[t + 1], ids[t + 2]});
  return cloud;
}

}  // namespace

PointCloud read_point_cloud(const std::string& path) {
  const std::string name = file_name(path);
  UMBRELLA_REQUIRE_AS(IoError, std::filesystem::exists(path), "scan file not found: ", path);
  const std::string ext = lower_extension(path);
  UMBRELLA_REQUIRE(std::filesystem::file_size(path) > 0, name, ": the file is empty");
  PointCloud cloud;
  if (ext == ".ply") {
    cloud = read_ply(path);
  } else if (ext == ".obj") {
    cloud = read_obj(path);
  } else if (ext == ".stl") {
    cloud = read_stl(path);
  } else {
    throw InvalidInput(str_cat(name, ": unsupported scan format '", ext, "' (supported: .ply, .obj, .stl)"));
  }
  UMBRELLA_REQUIRE(!cloud.points.empty(), name, ": the file contains no points");
  require_finite_points(cloud.points, name);
  return cloud;
}

core::TriangleMesh read_point_cloud_as_mesh(const std::string& path) {
  PointCloud c = read_point_cloud(path);
  UMBRELLA_REQUIRE(!c.faces.empty(), file_name(path),
                   ": the file contains no triangles (a surface mesh is needed)");
  core::TriangleMesh m;
  m.vertices = std::move(c.points);
  m.faces = std::move(c.faces);
  return m;
}

void write_deviation_ply(const std::string& path, const std::vector<core::Vec3>& points,
                         const std::vector<Rgb>& colors, const std::vector<double>& distance,
                         const std::vector<std::uint8_t>& trimmed, const std::vector<std::string>& comments) {
  const std::size_t n = points.size();
  UMBRELLA_REQUIRE(colors.size() == n && distance.size() == n && trimmed.size() == n,
                   "write_deviation_ply: points, colours, distances and flags differ in length");
  for (std::size_t i = 0; i < n; ++i)
    UMBRELLA_REQUIRE(points[i].allFinite() && std::isfinite(distance[i]), "write_deviation_ply: point ", i,
                     " is not finite; refusing to write ", path);
  core::write_file_atomically(path, [&](std::ostream& os) {
    os << "ply\nformat binary_little_endian 1.0\ncomment units mm\n";
    for (const std::string& c : comments) {
      std::string one_line = c;
      std::replace(one_line.begin(), one_line.end(), '\n', ' ');
      os << "comment " << one_line << "\n";
    }
    os << "element vertex " << n
       << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
          "property uchar blue\nproperty float distance\nproperty uchar trimmed\nend_header\n";
    constexpr std::size_t kRecord = 12 + 3 + 4 + 1;
    std::vector<char> buf;
    buf.reserve(kRecord * std::min<std::size_t>(n, 65536));
    for (std::size_t i = 0; i < n; ++i) {
      const float xyz[3] = {static_cast<float>(points[i].x()), static_cast<float>(points[i].y()),
                            static_cast<float>(points[i].z())};
      const float d = static_cast<float>(distance[i]);
      const char* a = reinterpret_cast<const char*>(xyz);
      buf.insert(buf.end(), a, a + 12);
      buf.insert(buf.end(), reinterpret_cast<const char*>(colors[i].data()),
                 reinterpret_cast<const char*>(colors[i].data()) + 3);
      buf.insert(buf.end(), reinterpret_cast<const char*>(&d), reinterpret_cast<const char*>(&d) + 4);
      buf.push_back(static_cast<char>(trimmed[i]));
      if (buf.size() >= kRecord * 65536 || i + 1 == n) {
        os.write(buf.data(), static_cast<std::streamsize>(buf.size()));
        buf.clear();
      }
    }
  });
}

DeviationPly read_deviation_ply(const std::string& path) {
  const std::string name = file_name(path);
  const std::string bytes = read_whole_file(path);
  const PlyHeader h = parse_ply_header(bytes, path);
  UMBRELLA_REQUIRE(!h.elements.empty() && h.elements[0].name == "vertex", name, ": no vertex element first");
  const PlyElement& e = h.elements[0];
  const int idx[9] = {property_index(e, "x"),        property_index(e, "y"),       property_index(e, "z"),
                      property_index(e, "red"),      property_index(e, "green"),   property_index(e, "blue"),
                      property_index(e, "distance"), property_index(e, "trimmed"), 0};
  for (int k = 0; k < 8; ++k) UMBRELLA_REQUIRE(idx[k] >= 0, name, ": not a deviation PLY (property missing)");
  DeviationPly out;
  out.comments = h.comments;
  PlyBodyReader body(bytes, h, name);
  body.read_element(e, [&](std::size_t, const std::vector<double>& v, const std::vector<int>&) {
    out.points.emplace_back(v[idx[0]], v[idx[1]], v[idx[2]]);
    out.colors.push_back({static_cast<std::uint8_t>(v[idx[3]]), static_cast<std::uint8_t>(v[idx[4]]),
                          static_cast<std::uint8_t>(v[idx[5]])});
    out.distance.push_back(v[idx[6]]);
    out.trimmed.push_back(static_cast<std::uint8_t>(v[idx[7]]));
  });
  return out;
}

}  // namespace umbrella::io
