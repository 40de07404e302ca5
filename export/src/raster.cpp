// Software rasteriser and PNG encoder for report pictures (see raster.hpp for why).
#include "umbrella/io/raster.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"

namespace umbrella::io {
namespace {

constexpr double kPi = 3.14159265358979323846;

// viridis (matplotlib's default colour map) sampled at t = k/9, k = 0..9, as the commonly
// published 10-colour table (#440154 ... #fde725); linear interpolation between the samples is
// close enough for report pictures.
constexpr std::array<std::uint32_t, 10> kViridis{0x440154, 0x482878, 0x3e4989, 0x31688e, 0x26828e,
                                                 0x1f9e89, 0x35b779, 0x6ece58, 0xb5de2b, 0xfde725};

std::uint8_t to_byte(double v) {
  return static_cast<std::uint8_t>(std::clamp(std::lround(255.0 * v), 0L, 255L));
}

// Camera basis: `forward` points from the eye into the scene.
struct Camera {
  core::Vec3 right, up, forward;
};

Camera camera_from_angles(double azimuth_deg, double elevation_deg) {
  const double az = azimuth_deg * kPi / 180, el = elevation_deg * kPi / 180;
  // The eye sits at direction (cos el cos az, cos el sin az, sin el) from the centre.
  const core::Vec3 to_eye(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  Camera c;
  c.forward = -to_eye;
  const core::Vec3 world_up(0, 0, 1);
  c.right = c.forward.cross(world_up);
  if (c.right.norm() < 1e-9) c.right = core::Vec3(1, 0, 0);  // looking straight down
  c.right.normalize();
  c.up = c.right.cross(c.forward).normalized();
  return c;
}

std::uint32_t crc32_of(const std::string& type, const std::string& data) {
  uLong crc = crc32(0L, Z_NULL, 0);
  crc = crc32(crc, reinterpret_cast<const Bytef*>(type.data()), static_cast<uInt>(type.size()));
  crc = crc32(crc, reinterpret_cast<const Bytef*>(data.data()), static_cast<uInt>(data.size()));
  return static_cast<std::uint32_t>(crc);
}

void put_u32(std::string& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<char>((v >> s) & 0xff));
}

void put_chunk(std::string& out, const std::string& type, const std::string& data) {
  put_u32(out, static_cast<std::uint32_t>(data.size()));
  out += type;
  out += data;
  put_u32(out, crc32_of(type, data));
}

}  // namespace

Rgb viridis(double t) {
  if (!std::isfinite(t)) t = 0;
  t = std::clamp(t, 0.0, 1.0);
  const double x = t * 9;
  const int i = std::min(8, static_cast<int>(x));
  const double f = x - i;
  auto channel = [&](int shift) {
    const double a = (kViridis[i] >> shift) & 0xff, b = (kViridis[i + 1] >> shift) & 0xff;
    return to_byte((a + f * (b - a)) / 255);
  };
  return {channel(16), channel(8), channel(0)};
}

void RenderOptions::validate() const {
  UMBRELLA_REQUIRE(width_px >= 1 && width_px <= 8192 && height_px >= 1 && height_px <= 8192,
                   "render: image size ", width_px, "x", height_px, " outside 1..8192 px");
  UMBRELLA_REQUIRE(supersampling >= 1 && supersampling <= 4, "render: supersampling ", supersampling,
                   " outside 1..4");
  UMBRELLA_REQUIRE(std::isfinite(azimuth_deg) && std::isfinite(elevation_deg),
                   "render: view angles must be finite");
}

std::vector<Rgb> colors_from_values(const std::vector<double>& values, double lo, double hi) {
  std::vector<Rgb> c(values.size());
  const double span = hi > lo ? hi - lo : 1.0;
  for (std::size_t i = 0; i < values.size(); ++i) c[i] = viridis((values[i] - lo) / span);
  return c;
}

Image render_mesh(const core::TriangleMesh& mesh, const std::vector<Rgb>& vertex_colors,
                  const RenderOptions& options) {
  options.validate();
  UMBRELLA_REQUIRE(!mesh.empty(), "render: the mesh is empty");
  UMBRELLA_REQUIRE(vertex_colors.size() == mesh.vertices.size(), "render: ", vertex_colors.size(),
                   " colours for ", mesh.vertices.size(), " vertices");
  const int n = static_cast<int>(mesh.vertices.size());
  for (const auto& f : mesh.faces)
    for (int v : f) UMBRELLA_REQUIRE(v >= 0 && v < n, "render: face index ", v, " out of range");

  const Camera cam = camera_from_angles(options.azimuth_deg, options.elevation_deg);
  // Project to camera coordinates (x right, y up, z depth along the view).
  std::vector<core::Vec3> p(n);
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (int i = 0; i < n; ++i) {
    const core::Vec3& v = mesh.vertices[i];
    UMBRELLA_REQUIRE(v.allFinite(), "render: vertex ", i, " is not finite");
    p[i] = core::Vec3(v.dot(cam.right), v.dot(cam.up), v.dot(cam.forward));
    xmin = std::min(xmin, p[i].x());
    xmax = std::max(xmax, p[i].x());
    ymin = std::min(ymin, p[i].y());
    ymax = std::max(ymax, p[i].y());
  }
  for (const core::Vec3& v : options.frame_points) {
    UMBRELLA_REQUIRE(v.allFinite(), "render: a frame point is not finite");
    const double x = v.dot(cam.right), y = v.dot(cam.up);
    xmin = std::min(xmin, x), xmax = std::max(xmax, x);
    ymin = std::min(ymin, y), ymax = std::max(ymax, y);
  }
  const int ss = options.supersampling;
  const int W = options.width_px * ss, H = options.height_px * ss;
  const double margin = 0.04;
  const double sx = (1 - 2 * margin) * W / std::max(xmax - xmin, 1e-12);
  const double sy = (1 - 2 * margin) * H / std::max(ymax - ymin, 1e-12);
  const double s = std::min(sx, sy);
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  for (auto& q : p) {
    q.x() = 0.5 * W + s * (q.x() - cx);
    q.y() = 0.5 * H - s * (q.y() - cy);  // image rows grow downwards
  }

  std::vector<double> depth(static_cast<std::size_t>(W) * H, std::numeric_limits<double>::infinity());
  std::vector<std::array<float, 3>> color(static_cast<std::size_t>(W) * H);
  const std::array<float, 3> bg{static_cast<float>(options.background.r),
                                static_cast<float>(options.background.g),
                                static_cast<float>(options.background.b)};
  std::fill(color.begin(), color.end(), bg);
  // A key light from over the viewer's left shoulder; two-sided so thin tubes seen from inside
  // (or meshes with mixed orientation) are never black.
  const core::Vec3 light = (-cam.forward + 0.5 * cam.up - 0.4 * cam.right).normalized();

  for (const auto& f : mesh.faces) {
    const core::Vec3 &a = p[f[0]], &b = p[f[1]], &c = p[f[2]];
    const core::Vec3 n3 =
        (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    const double nn = n3.norm();
    if (nn <= 0) continue;  // degenerate face: nothing to draw
    const double shade = 0.35 + 0.65 * std::abs(n3.dot(light)) / nn;
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(W - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(H - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    const Rgb &ca = vertex_colors[f[0]], &cb = vertex_colors[f[1]], &cc = vertex_colors[f[2]];
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        // Barycentric coordinates of the pixel centre.
        const double w0 = ((b.x() - px) * (c.y() - py) - (c.x() - px) * (b.y() - py)) / area;
        const double w1 = ((c.x() - px) * (a.y() - py) - (a.x() - px) * (c.y() - py)) / area;
        const double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double z = w0 * a.z() + w1 * b.z() + w2 * c.z();
        const std::size_t k = static_cast<std::size_t>(y) * W + x;
        if (z >= depth[k]) continue;
        depth[k] = z;
        color[k] = {static_cast<float>(shade * (w0 * ca.r + w1 * cb.r + w2 * cc.r)),
                    static_cast<float>(shade * (w0 * ca.g + w1 * cb.g + w2 * cc.g)),
                    static_cast<float>(shade * (w0 * ca.b + w1 * cb.b + w2 * cc.b))};
      }
  }

  Image img;
  img.width = options.width_px;
  img.height = options.height_px;
  img.pixels.resize(static_cast<std::size_t>(img.width) * img.height);
  const double norm = 1.0 / (ss * ss);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      double r = 0, g = 0, b = 0;
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) {
          const auto& c = color[static_cast<std::size_t>(y * ss + j) * W + (x * ss + i)];
          r += c[0];
          g += c[1];
          b += c[2];
        }
      img.at(x, y) = {to_byte(r * norm / 255), to_byte(g * norm / 255), to_byte(b * norm / 255)};
    }
  return img;
}

std::string encode_png(const Image& image) {
  UMBRELLA_REQUIRE(image.width > 0 && image.height > 0 &&
                       image.pixels.size() == static_cast<std::size_t>(image.width) * image.height,
                   "png: image of ", image.width, "x", image.height, " has ", image.pixels.size(), " pixels");
  // Each scanline starts with filter type 0 (none); zlib does the compression.
  std::string raw;
  raw.reserve(static_cast<std::size_t>(image.height) * (1 + 3 * image.width));
  for (int y = 0; y < image.height; ++y) {
    raw.push_back('\0');
    for (int x = 0; x < image.width; ++x) {
      const Rgb& c = image.at(x, y);
      raw.push_back(static_cast<char>(c.r));
      raw.push_back(static_cast<char>(c.g));
      raw.push_back(static_cast<char>(c.b));
    }
  }
  uLongf bound = compressBound(static_cast<uLong>(raw.size()));
  std::string z(bound, '\0');
  const int rc = compress2(reinterpret_cast<Bytef*>(z.data()), &bound,
                           reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()), 9);
  if (rc != Z_OK) throw Error(str_cat("png: zlib compression failed (", rc, ")"));
  z.resize(bound);

  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  put_u32(ihdr, static_cast<std::uint32_t>(image.width));
  put_u32(ihdr, static_cast<std::uint32_t>(image.height));
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8-bit, RGB, deflate, adaptive filter, no interlace
  put_chunk(out, "IHDR", ihdr);
  put_chunk(out, "IDAT", z);
  put_chunk(out, "IEND", "");
  return out;
}

void write_png(const std::string& path, const Image& image) {
  const std::string bytes = encode_png(image);
  core::write_file_atomically(
      path, [&](std::ostream& os) { os.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

std::string base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (static_cast<std::uint8_t>(bytes[i]) << 16) |
                            (static_cast<std::uint8_t>(bytes[i + 1]) << 8) |
                            static_cast<std::uint8_t>(bytes[i + 2]);
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(kAlphabet[(v >> 6) & 63]);
    out.push_back(kAlphabet[v & 63]);
  }
  if (i < bytes.size()) {
    std::uint32_t v = static_cast<std::uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<std::uint8_t>(bytes[i + 1]) << 8;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

std::string base64_decode(const std::string& text) {
  UMBRELLA_REQUIRE(text.size() % 4 == 0, "base64: length ", text.size(), " is not a multiple of 4");
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    std::uint32_t v = 0;
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = text[i + k];
      // Padding only in the last two places of the last group.
      if (c == '=' && i + 4 == text.size() && k >= 2 && (k == 3 || text[i + 3] == '=')) {
        ++pad;
        v <<= 6;
        continue;
      }
      const int d = value(c);
      UMBRELLA_REQUIRE(d >= 0 && pad == 0, "base64: bad character at offset ", i + k);
      v = (v << 6) | static_cast<std::uint32_t>(d);
    }
    out.push_back(static_cast<char>((v >> 16) & 255));
    if (pad < 2) out.push_back(static_cast<char>((v >> 8) & 255));
    if (pad < 1) out.push_back(static_cast<char>(v & 255));
  }
  return out;
}

}  // namespace umbrella::io
