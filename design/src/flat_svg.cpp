#include "umbrella/design/flat_svg.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"

namespace umbrella::design {
using core::Vec2;

namespace {
/// A perceptually ordered blue -> yellow ramp (piecewise linear through viridis-like stops).
std::string colour(double x) {
  static const std::array<std::array<double, 3>, 5> stops{
      {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}}};
  x = std::clamp(x, 0.0, 1.0) * (stops.size() - 1);
  const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(x), stops.size() - 2);
  const double f = x - static_cast<double>(i);
  char buf[16];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x",
                static_cast<int>(std::lround(stops[i][0] * (1 - f) + stops[i + 1][0] * f)),
                static_cast<int>(std::lround(stops[i][1] * (1 - f) + stops[i + 1][1] * f)),
                static_cast<int>(std::lround(stops[i][2] * (1 - f) + stops[i + 1][2] * f)));
  return buf;
}
}  // namespace

void write_flat_svg(const std::string& path, const DesignResult& res) {
  const auto& fl = res.flat;
  const auto& d = res.design;
  UMBRELLA_REQUIRE(!fl.uv.empty() && !res.grid.cells.empty(), "write_flat_svg: nothing to plot");
  Vec2 lo = Vec2::Constant(1e300), hi = Vec2::Constant(-1e300);
  for (const auto& p : fl.uv) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double size = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  const double margin = 0.05 * size, bar = 0.25 * size;
  const double W = hi.x() - lo.x() + 2 * margin + bar, H = hi.y() - lo.y() + 2 * margin;
  // SVG y points down: flip y.
  auto X = [&](const Vec2& p) { return p.x() - lo.x() + margin; };
  auto Y = [&](const Vec2& p) { return hi.y() - p.y() + margin; };
  double smin = res.report.sigma_min, smax = res.report.sigma_max;
  if (!(smax > smin)) smax = smin + 1e-9;
  const double stroke = 0.002 * size;
  core::write_file_atomically(path, [&](std::ostream& os) {
    os << std::setprecision(7);
    os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "mm\" height=\"" << H
       << "mm\" viewBox=\"0 0 " << W << ' ' << H << "\">\n";
    os << "<title>" << d.name
       << ": flattened target, grid and scale factors (units: mm, flat map normalised to the "
       << "target's area)</title>\n";
    os << "<g fill=\"none\" stroke=\"#bbbbbb\" stroke-width=\"" << 0.5 * stroke << "\">\n";
    for (const auto& t : fl.surface.faces) {
      os << "<polygon points=\"";
      for (int v : t) os << X(fl.uv[v]) << ',' << Y(fl.uv[v]) << ' ';
      os << "\"/>\n";
    }
    os << "</g>\n<g stroke=\"#222222\" stroke-width=\"" << stroke << "\">\n";
    for (std::size_t c = 0; c < res.grid.cells.size(); ++c) {
      const double s = d.umbrellas[c].scale_factor;
      os << "<polygon fill=\"" << colour((s - smin) / (smax - smin)) << "\" points=\"";
      for (int v : res.grid.cells[c]) os << X(res.grid.vertices[v]) << ',' << Y(res.grid.vertices[v]) << ' ';
      os << "\"><title>umbrella " << c << ": sigma " << s << "</title></polygon>\n";
    }
    os << "</g>\n<polygon fill=\"none\" stroke=\"#000000\" stroke-width=\"" << 2 * stroke << "\" points=\"";
    for (int v : fl.boundary) os << X(fl.uv[v]) << ',' << Y(fl.uv[v]) << ' ';
    os << "\"/>\n";
    // Colour bar with its labels.
    const double bx = W - 0.8 * bar, by = margin, bw = 0.15 * bar, bh = H - 2 * margin;
    const int n = 32;
    for (int i = 0; i < n; ++i)
      os << "<rect x=\"" << bx << "\" y=\"" << by + bh * (n - 1 - i) / n << "\" width=\"" << bw
         << "\" height=\"" << bh / n * 1.02 << "\" fill=\"" << colour((i + 0.5) / n) << "\"/>\n";
    const double fs = 0.03 * size;
    os << "<g font-family=\"sans-serif\" font-size=\"" << fs << "\">\n";
    os << "<text x=\"" << bx + 1.3 * bw << "\" y=\"" << by + fs << "\">σ " << std::setprecision(4) << smax
       << "</text>\n";
    os << "<text x=\"" << bx + 1.3 * bw << "\" y=\"" << by + bh << "\">σ " << smin << "</text>\n";
    os << "<text x=\"" << margin << "\" y=\"" << H - 0.3 * margin << "\">" << res.grid.cells.size()
       << " cells, grid edge " << std::setprecision(4) << res.grid.cell_size
       << " mm (flat units; rest footprint edge " << res.report.rest_edge << " mm); units: mm</text>\n";
    os << "</g>\n</svg>\n";
  });
}

}  // namespace umbrella::design
