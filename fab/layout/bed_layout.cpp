// SLS build-volume arrangement (issue #7). See bed_layout.hpp for the bodies, the placement
// convention and the layout rules. Longer than most files on purpose: it is one algorithm (bodies
// → height bands → nested footprints → stacked bands → beds, with its independent validator and
// the shelf baseline it is measured against), whose steps share the band and footprint types.
#include "umbrella/fab/layout/bed_layout.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <sstream>

#include "../parts/polygon_ops.hpp"
#include "layout_common.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::fab {

using core::Mat3;
using core::Vec2;
using core::Vec3;
using layout_detail::convex_hull;
using layout_detail::fmt_num;
using layout_detail::inflated_hull;
using layout_detail::kNm;
using layout_detail::kPi;
using layout_detail::rotated_extent;
using layout_detail::to_item;
using layout_detail::xml_escape;

namespace {
constexpr double kTolMm = 1e-3;  // 1 µm: nesting inflation margin and validator tolerance
// Footprints grow by gap/2 with an 8-gon per hull vertex: at most 8 % of gap/2 too much (0.12 mm
// for the default 3 mm gap), and half the no-fit-polygon vertices of a 16-gon (hundreds of
// bodies per band make the nesting time grow with them).
constexpr int kFootprintDirs = 8;

Mat3 rot_z(double deg) {
  const double a = deg * kPi / 180.0, c = std::cos(a), s = std::sin(a);
  Mat3 R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

// Corners of a part's prism in rest coordinates: its outer outline at both faces. Pockets only
// remove material, so the convex hull of these points contains the part.
void append_corners(const Part& p, std::vector<Vec3>& out) {
  for (const auto& q : p.outline.outer.points) {
    out.push_back(p.placement.to_world(q, p.z0));
    out.push_back(p.placement.to_world(q, p.z1));
  }
}

std::vector<Vec3> body_corners(const PartSet& set, const BedBody& b) {
  std::vector<Vec3> pts;
  for (const auto& name : b.parts) {
    const Part* p = set.find(name);
    UMBRELLA_REQUIRE_AS(Error, p != nullptr, "bed layout: body ", b.name, " names unknown part ", name);
    append_corners(*p, pts);
  }
  return pts;
}

// Orientation O laying a prismatic part on its largest support face, i.e. the largest of its two
// caps (outline area) and the side faces on the convex hull of its outline (edge length ×
// thickness), the lower resulting height among faces of equal area (within 0.1 %; a hexagonal
// spacer 1.5 ×
// its across-flats long has cap and sides of one area, and lies 8 instead of 12 mm high on a
// side): O maps that face's outward normal to −z, so the face rests on the band floor.
Mat3 largest_face_down(const Part& p) {
  const Vec3 ez = p.placement.z_axis();
  double best = io::area(p.outline), best_h = p.thickness();
  Vec3 e1 = p.placement.x_axis, e3 = ez;  // the z0 cap down: O = local frame
  const io::Polygon2 h = convex_hull(p.outline.outer.points);
  const std::size_t n = h.points.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 d = h.points[(i + 1) % n] - h.points[i];
    const double a = d.norm() * p.thickness();
    const Vec2 out = Vec2(d.y(), -d.x()) / d.norm();  // outward normal of a CCW hull edge
    double lo = 1e300, hi = -1e300;
    for (const auto& q : h.points) {
      lo = std::min(lo, out.dot(q));
      hi = std::max(hi, out.dot(q));
    }
    const bool tie = std::abs(a - best) <= 1e-3 * best;  // equal within 0.1 %
    if (!(a > best && !tie) && !(tie && hi - lo < best_h - kTolMm)) continue;
    best = std::max(a, best);
    best_h = hi - lo;
    e3 = -(out.x() * p.placement.x_axis + out.y() * p.placement.y_axis).normalized();
    e1 = ez;
  }
  Mat3 O;
  O.row(0) = e1.transpose();
  O.row(1) = e3.cross(e1).transpose();
  O.row(2) = e3.transpose();
  return O;
}

struct Extent {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  Vec3 size() const { return hi - lo; }
};
Extent extent_of(const std::vector<Vec3>& pts, const Mat3& M) {
  Extent e;
  for (const auto& p : pts) {
    const Vec3 q = M * p;
    e.lo = e.lo.cwiseMin(q);
    e.hi = e.hi.cwiseMax(q);
  }
  return e;
}
std::vector<Vec2> projected(const std::vector<Vec3>& pts, const Mat3& M) {
  std::vector<Vec2> out;
  out.reserve(pts.size());
  for (const auto& p : pts) out.push_back((M * p).head<2>());
  return out;
}

std::string size_text(const Vec3& s) {
  return fmt_num(s.x(), 1) + " x " + fmt_num(s.y(), 1) + " x " + fmt_num(s.z(), 1) + " mm";
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// Options

void BedOptions::validate() const {
  for (double v : {width_mm, depth_mm, height_mm})
    UMBRELLA_REQUIRE(std::isfinite(v) && v != 0, "--bed: bed size must be positive, got ", width_mm, " x ",
                     depth_mm, " x ", height_mm, " mm");
  UMBRELLA_REQUIRE(std::isfinite(gap_mm), "--gap: not a number");
  UMBRELLA_REQUIRE(std::isfinite(margin_mm) && margin_mm >= 0, "--margin: must be >= 0 mm, got ", margin_mm);
  UMBRELLA_REQUIRE(copies >= 1, "--copies: must be >= 1, got ", copies);
  UMBRELLA_REQUIRE(!rotations_deg.empty(), "--rotations: at least one angle is needed");
  for (double r : rotations_deg) UMBRELLA_REQUIRE(std::isfinite(r), "--rotations: angle is not a number");
  UMBRELLA_REQUIRE(accuracy > 0 && accuracy <= 1, "accuracy: must lie in (0, 1], got ", accuracy);
}

std::string placement_label(const BedLayout& L, const BedPlacement& p) {
  return L.bodies.at(p.body).name + " #" + std::to_string(p.copy);
}

std::string placement_object_name(const BedLayout& L, const BedPlacement& p) {
  // Copy first: a slicer's object tree then groups each copy's bodies together.
  return "copy" + std::to_string(p.copy) + "/" + L.bodies.at(p.body).name;
}

HullPrism placed_hull_prism(const PartSet& set, const BedLayout& L, const BedPlacement& pp) {
  const std::vector<Vec3> pts = body_corners(set, L.bodies.at(pp.body));
  HullPrism h;
  std::vector<Vec2> xy;
  xy.reserve(pts.size());
  h.z0 = 1e300;
  h.z1 = -1e300;
  for (const auto& p : pts) {
    const Vec3 q = pp.matrix * p + pp.translation;
    xy.push_back(q.head<2>());
    h.z0 = std::min(h.z0, q.z());
    h.z1 = std::max(h.z1, q.z());
  }
  h.hull = convex_hull(xy);
  return h;
}

// ---------------------------------------------------------------------------------------------
// Arrangement

namespace {
// One way to stand a body on the band floor.
struct Candidate {
  const char* name = "as-built";
  Mat3 O = Mat3::Identity();
  double height = 0, zmin = 0;
  io::Polygon2 footprint;  // convex hull of the XY projection after O, grown by half the gap
  double footprint_area = 0;
};

struct Arranger {
  const BedOptions& opt;
  BedLayout& L;
  double half = 0, inset = 0, bw = 0, bd = 0;
  libnest2d::Box bin;
  libnest2d::NestConfig<libnest2d::NfpPlacer, libnest2d::FirstFitSelection> cfg;

  Arranger(const BedOptions& o, BedLayout& layout) : opt(o), L(layout) {
    half = 0.5 * L.gap_mm + kTolMm;  // each footprint grows by half the gap
    // The bin is the bed minus margin, grown back by the footprints' inflation (they may reach it).
    inset = L.margin_mm - half + kTolMm;
    bw = L.width_mm - 2 * inset;
    bd = L.depth_mm - 2 * inset;
    const auto lo = static_cast<ClipperLib::cInt>(std::llround(inset * kNm));
    bin = libnest2d::Box({lo, lo}, {static_cast<ClipperLib::cInt>(std::llround((inset + bw) * kNm)),
                                    static_cast<ClipperLib::cInt>(std::llround((inset + bd) * kNm))});
    cfg.placer_config.rotations.clear();
    for (double r : opt.rotations_deg) cfg.placer_config.rotations.emplace_back(r * kPi / 180.0);
    cfg.placer_config.alignment = libnest2d::NfpPlacer::Config::Alignment::BOTTOM_LEFT;
    cfg.placer_config.starting_point = libnest2d::NfpPlacer::Config::Alignment::BOTTOM_LEFT;
    cfg.placer_config.accuracy = static_cast<float>(opt.accuracy);
    cfg.placer_config.parallel = false;  // deterministic and polite on shared cores
  }

  bool fits_floor(const io::Polygon2& fp) const {
    for (double r : opt.rotations_deg) {
      const Vec2 e = rotated_extent(fp, r);
      if (e.x() < bw && e.y() < bd) return true;
    }
    return false;
  }

  // The body's orientations that fit the bed: as built, and for a single part its largest face
  // down. Throws InvalidInput naming the body and its size when none fits.
  std::vector<Candidate> candidates(const PartSet& set, const BedBody& b,
                                    const std::vector<Vec3>& pts) const {
    std::vector<Candidate> all(1);
    if (opt.lay_flat && b.parts.size() == 1) {
      all.emplace_back();
      all.back().name = "on-face";
      all.back().O = largest_face_down(*set.find(b.parts[0]));
    }
    std::vector<Candidate> ok;
    for (auto& c : all) {
      const Extent e = extent_of(pts, c.O);
      c.height = e.size().z();
      c.zmin = e.lo.z();
      c.footprint = inflated_hull(projected(pts, c.O), half, kFootprintDirs);
      c.footprint_area = std::abs(io::signed_area(c.footprint));
      if (c.height <= L.height_mm - 2 * L.margin_mm + kTolMm && fits_floor(c.footprint)) ok.push_back(c);
    }
    UMBRELLA_REQUIRE(!ok.empty(), b.name, ": ", size_text(extent_of(pts, Mat3::Identity()).size()),
                     " (as built", all.size() > 1 ? ", or laid on its largest face" : "",
                     ") does not fit the ", L.width_mm, " x ", L.depth_mm, " x ", L.height_mm,
                     " mm bed with ", L.margin_mm, " mm margin and ", L.gap_mm,
                     " mm gap at any allowed rotation (--bed, --margin, --gap, --rotations)");
    return ok;
  }

  libnest2d::Item item(const Candidate& c) const {
    libnest2d::Item it = to_item(c.footprint);
    // libnest2d's first-fit selection places higher priority first: tallest first (height in µm),
    // so the tall bodies open the bands and shorter ones fill the space left around them.
    it.priority(static_cast<int>(std::llround(c.height * 1000)));
    return it;
  }

  // Nests `items` (fixed ones preloaded in their bins); stops once an item is put into a bin
  // >= `max_bins` (when max_bins > 0). Returns the number of bins.
  std::size_t nest(std::vector<libnest2d::Item>& items, int max_bins) const {
    bool overflow = false;
    libnest2d::NestControl ctl;
    if (max_bins > 0) {
      ctl.progressfn = [&](unsigned) {
        for (const auto& it : items) overflow = overflow || it.binId() >= max_bins;
      };
      ctl.stopcond = [&] { return overflow; };
    }
    return libnest2d::nest(items, bin, 0, cfg, ctl);
  }

  // Identical bodies on a regular grid of their footprints' boxes (the best allowed rotation).
  // libnest2d's greedy placement of a few large identical convex bodies can leave a band with
  // fewer bodies than a plain grid holds (three hexagonal dome pieces instead of 2 x 2 on the
  // default bed), so the grid is used when it needs fewer bands. Returns bodies per band.
  int grid(const Candidate& c, double& rot_deg, Vec2& pitch) const {
    int best = 0;
    for (double r : opt.rotations_deg) {
      const Vec2 e = rotated_extent(c.footprint, r);
      const int k = static_cast<int>(std::floor(bw / e.x())) * static_cast<int>(std::floor(bd / e.y()));
      if (k > best) {
        best = k;
        rot_deg = r;
        pitch = e;
      }
    }
    return best;
  }

  void record(const libnest2d::Item& it, int body, int copy, const Candidate& c, int band) {
    BedPlacement pp;
    pp.body = body;
    pp.copy = copy;
    pp.band = band;
    pp.orientation = c.name;
    pp.rotation_deg = static_cast<double>(it.rotation()) * 180.0 / kPi;
    const auto t = it.translation();
    pp.matrix = rot_z(pp.rotation_deg) * c.O;
    pp.translation = Vec3(static_cast<double>(t.X) / kNm, static_cast<double>(t.Y) / kNm, -c.zmin);
    if (band >= static_cast<int>(L.bands.size())) L.bands.resize(band + 1);
    L.bands[band].height_mm = std::max(L.bands[band].height_mm, c.height);
    L.placed.push_back(pp);
  }
};
}  // namespace

namespace {
// Checks the profile (SLS) and options, then resolves the bed size, gap, margin and copies against
// the profile, and the bodies: the one-piece print (every non-spacer part, as `export --stl` writes
// it) and the spacers as loose parts.
void init_bed_layout(const PartSet& set, const ProcessProfile& prof, const BedOptions& opt, BedLayout& L) {
  UMBRELLA_REQUIRE(prof.process == Process::Sls, "--process: build-volume layouts need an sls profile (",
                   prof.name, " is a ", to_string(prof.process), " profile)");
  opt.validate();
  L.design = set.design_name;
  L.profile = prof.name;
  L.width_mm = opt.width_mm > 0 ? opt.width_mm : prof.bed_width_mm;
  L.depth_mm = opt.depth_mm > 0 ? opt.depth_mm : prof.bed_depth_mm;
  L.height_mm = opt.height_mm > 0 ? opt.height_mm : prof.bed_height_mm;
  L.gap_mm = opt.gap_mm >= 0 ? opt.gap_mm : prof.bed_gap_mm;
  L.margin_mm = opt.margin_mm;
  L.copies = opt.copies;
  UMBRELLA_REQUIRE(2 * L.margin_mm < std::min({L.width_mm, L.depth_mm, L.height_mm}),
                   "--margin: ", L.margin_mm, " mm leaves no room in a ", L.width_mm, " x ", L.depth_mm,
                   " x ", L.height_mm, " mm bed");
  BedBody piece;
  piece.name = "piece";
  std::vector<BedBody> loose;
  for (const auto& p : set.parts) {
    if (p.kind != PartKind::Spacer) {
      piece.parts.push_back(p.name);
      piece.volume_mm3 += p.analytic_volume();
    } else if (opt.spacers) {
      BedBody b;
      b.name = p.name;
      b.parts = {p.name};
      b.volume_mm3 = p.analytic_volume();
      loose.push_back(b);
    }
  }
  const bool has_piece = !piece.parts.empty();
  if (has_piece) L.bodies.push_back(piece);
  for (auto& b : loose) L.bodies.push_back(std::move(b));
  UMBRELLA_REQUIRE(!L.bodies.empty(), "layout: the design has no parts to print");
}

// Used height, parts volume and packing densities per bed and overall, from the placements'
// bounds (shared by the arrangement and the baseline).
void bed_statistics(BedLayout& L) {
  L.parts_volume_mm3 = 0;
  for (auto& bed : L.beds) bed.used_height_mm = bed.parts_volume_mm3 = 0;
  for (const auto& pp : L.placed) {
    BedInfo& bed = L.beds[pp.bed];
    bed.used_height_mm = std::max(bed.used_height_mm, pp.hi.z());
    bed.parts_volume_mm3 += L.bodies[pp.body].volume_mm3;
  }
  const double floor_area = L.width_mm * L.depth_mm;
  double used = 0;
  for (auto& bed : L.beds) {
    bed.density_used = bed.parts_volume_mm3 / (floor_area * bed.used_height_mm);
    bed.density_full = bed.parts_volume_mm3 / (floor_area * L.height_mm);
    used += floor_area * bed.used_height_mm;
    L.parts_volume_mm3 += bed.parts_volume_mm3;
  }
  L.density_used = L.parts_volume_mm3 / used;
  L.density_full = L.parts_volume_mm3 / (floor_area * L.height_mm * static_cast<double>(L.beds.size()));
}

}  // namespace

BedLayout arrange_sls_bed(const PartSet& set, const ProcessProfile& prof, const BedOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  BedLayout L;
  init_bed_layout(set, prof, opt, L);
  const bool has_piece = L.bodies.front().name == "piece";

  Arranger A(opt, L);
  std::vector<std::vector<Vec3>> corners;
  std::vector<std::vector<Candidate>> cands;
  for (const auto& b : L.bodies) {
    corners.push_back(body_corners(set, b));
    cands.push_back(A.candidates(set, b, corners.back()));
  }
  auto lowest = [](const std::vector<Candidate>& cs) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < cs.size(); ++i)
      if (cs[i].height < cs[best].height - kTolMm) best = i;
    return best;
  };

  // 1. The pieces: libnest2d, or a grid of their footprints when that needs fewer bands. Every
  //    band holding pieces is as tall as a piece.
  std::vector<libnest2d::Item> fixed;
  int piece_bands = 0;
  const std::size_t first_loose = has_piece ? 1 : 0;
  if (has_piece) {
    const Candidate& pc = cands[0][0];
    std::vector<libnest2d::Item> items(static_cast<std::size_t>(L.copies), A.item(pc));
    const int nested_bands = static_cast<int>(A.nest(items, 0));
    double rot = 0;
    Vec2 pitch = Vec2::Zero();
    const int per_band = A.grid(pc, rot, pitch);
    const int grid_bands = per_band > 0 ? (L.copies + per_band - 1) / per_band : nested_bands + 1;
    if (grid_bands < nested_bands) {
      // Footprint's box corner after rotation, so slot (ix, iy) starts at the bin corner + pitch.
      Vec2 lo(1e300, 1e300);
      for (const auto& q : pc.footprint.points) lo = lo.cwiseMin(layout_detail::rotated(q, rot));
      const int nx = static_cast<int>(std::floor(A.bw / pitch.x()));
      for (int c = 0; c < L.copies; ++c) {
        const int slot = c % per_band, ix = slot % nx, iy = slot / nx;
        const Vec2 t = Vec2(A.inset, A.inset) + Vec2(ix * pitch.x(), iy * pitch.y()) - lo;
        items[c].rotation(rot * kPi / 180.0);
        items[c].translation({static_cast<ClipperLib::cInt>(std::llround(t.x() * kNm)),
                              static_cast<ClipperLib::cInt>(std::llround(t.y() * kNm))});
        items[c].binId(c / per_band);
      }
    }
    for (int c = 0; c < L.copies; ++c) {
      UMBRELLA_REQUIRE_AS(Error, items[c].binId() >= 0, "piece #", c + 1,
                          ": libnest2d left the body unplaced");
      piece_bands = std::max(piece_bands, items[c].binId() + 1);
      // A fresh item, not a copy: a copied libnest2d::Item keeps iterators into the original's
      // cached transformed shape (its reference vertex), which then dangle.
      fixed.push_back(A.item(pc));
      fixed.back().rotation(items[c].rotation());
      fixed.back().translation(items[c].translation());
      fixed.back().markAsFixedInBin(items[c].binId());
    }
  }

  // 2. Loose parts into the space around the pieces, each in its smallest-footprint orientation
  //    that is no taller than the piece bands (free volume there: those bands are as tall anyway).
  struct Pending {
    int body, copy;
  };
  std::vector<Pending> pending;
  if (piece_bands > 0 && first_loose < L.bodies.size()) {
    std::vector<libnest2d::Item> items;
    for (const auto& f : fixed) {  // fresh copies (see above)
      items.push_back(A.item(cands[0][0]));
      items.back().rotation(f.rotation());
      items.back().translation(f.translation());
      items.back().markAsFixedInBin(f.binId());
    }
    std::vector<Pending> who;
    std::vector<std::size_t> choice;
    for (int c = 1; c <= L.copies; ++c)
      for (std::size_t b = first_loose; b < L.bodies.size(); ++b) {
        std::size_t best = cands[b].size();
        for (std::size_t k = 0; k < cands[b].size(); ++k)
          if (cands[b][k].height <= cands[0][0].height + kTolMm &&
              (best == cands[b].size() || cands[b][k].footprint_area < cands[b][best].footprint_area))
            best = k;
        if (best == cands[b].size()) {
          pending.push_back({static_cast<int>(b), c});
          continue;
        }
        items.push_back(A.item(cands[b][best]));
        who.push_back({static_cast<int>(b), c});
        choice.push_back(best);
      }
    A.nest(items, piece_bands);
    // libnest2d's final alignment moves a bin's whole pile, fixed items included: read the pieces
    // back from this run.
    for (std::size_t c = 0; c < fixed.size(); ++c) fixed[c].translation(items[c].translation());
    for (std::size_t i = 0; i < who.size(); ++i) {
      const libnest2d::Item& it = items[fixed.size() + i];
      if (it.binId() >= 0 && it.binId() < piece_bands)
        A.record(it, who[i].body, who[i].copy, cands[who[i].body][choice[i]], it.binId());
      else
        pending.push_back(who[i]);
    }
  } else {
    for (int c = 1; c <= L.copies; ++c)
      for (std::size_t b = first_loose; b < L.bodies.size(); ++b) pending.push_back({static_cast<int>(b), c});
  }

  for (std::size_t c = 0; c < fixed.size(); ++c)
    A.record(fixed[c], 0, static_cast<int>(c) + 1, cands[0][0], fixed[c].binId());

  // 3. The rest in their lowest orientation (laid on the largest face) into new bands.
  if (!pending.empty()) {
    std::vector<libnest2d::Item> items;
    for (const auto& p : pending) items.push_back(A.item(cands[p.body][lowest(cands[p.body])]));
    const std::size_t n = A.nest(items, 0);
    for (std::size_t i = 0; i < items.size(); ++i) {
      const int bin = items[i].binId();
      UMBRELLA_REQUIRE_AS(Error, bin >= 0 && bin < static_cast<int>(n), L.bodies[pending[i].body].name, " #",
                          pending[i].copy, ": libnest2d left the body unplaced");
      A.record(items[i], pending[i].body, pending[i].copy,
               cands[pending[i].body][lowest(cands[pending[i].body])], piece_bands + bin);
    }
  }
  // Placements in copy, body order (stable, whatever the steps did).
  std::stable_sort(L.placed.begin(), L.placed.end(), [](const BedPlacement& a, const BedPlacement& b) {
    return a.copy != b.copy ? a.copy < b.copy : a.body < b.body;
  });
  for (std::size_t i = 0; i < L.placed.size(); ++i)
    L.bands[L.placed[i].band].placements.push_back(static_cast<int>(i));

  // Bands into beds, first-fit decreasing by height: each bed stacks its bands from the floor
  // (margin) up with the gap between them.
  const std::size_t nbands = L.bands.size();
  std::vector<int> order(nbands);
  for (std::size_t b = 0; b < nbands; ++b) order[b] = static_cast<int>(b);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return L.bands[a].height_mm > L.bands[b].height_mm; });
  std::vector<double> cursor;  // next band floor per bed
  for (int b : order) {
    BedBand& band = L.bands[b];
    std::size_t bed = 0;
    while (bed < cursor.size() && cursor[bed] + band.height_mm > L.height_mm - L.margin_mm + 0.5 * kTolMm)
      ++bed;
    if (bed == cursor.size()) {
      cursor.push_back(L.margin_mm);
      L.beds.emplace_back();
    }
    band.bed = static_cast<int>(bed);
    band.z0_mm = cursor[bed];
    cursor[bed] += band.height_mm + L.gap_mm + kTolMm;
    L.beds[bed].bands.push_back(b);
  }
  for (auto& pp : L.placed) {
    const BedBand& band = L.bands[pp.band];
    pp.bed = band.bed;
    pp.translation.z() += band.z0_mm;
    const Extent e = extent_of(corners[pp.body], pp.matrix);
    pp.lo = e.lo + pp.translation;
    pp.hi = e.hi + pp.translation;
  }
  bed_statistics(L);
  L.nest_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  validate_bed(set, L);
  spdlog::info(
      "layout: {} bodies ({} copies) in {} bands on {} beds, density {:.1f} % of the used volume, "
      "{:.1f} % of the bed, {:.2f} s",
      L.placed.size(), L.copies, L.bands.size(), L.beds.size(), 100 * L.density_used, 100 * L.density_full,
      L.nest_seconds);
  return L;
}

BedLayout shelf_pack_bed_baseline(const PartSet& set, const ProcessProfile& prof, const BedOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  BedLayout L;
  init_bed_layout(set, prof, opt, L);
  const double m = L.margin_mm, g = L.gap_mm, W = L.width_mm, D = L.depth_mm, H = L.height_mm;
  std::vector<Extent> ext;
  for (const auto& b : L.bodies) {
    ext.push_back(extent_of(body_corners(set, b), Mat3::Identity()));
    const Vec3 size = ext.back().size();
    UMBRELLA_REQUIRE(size.x() <= W - 2 * m && size.y() <= D - 2 * m && size.z() <= H - 2 * m, b.name, ": ",
                     size_text(size), " (as built) does not fit the ", W, " x ", D, " x ", H, " mm bed with ",
                     m, " mm margin (shelf baseline, no rotation)");
  }
  struct Box {
    int body, copy;
  };
  std::vector<Box> boxes;
  for (int c = 1; c <= L.copies; ++c)
    for (std::size_t b = 0; b < L.bodies.size(); ++b) boxes.push_back({static_cast<int>(b), c});
  std::stable_sort(boxes.begin(), boxes.end(), [&](const Box& a, const Box& b) {
    return ext[a.body].size().z() > ext[b.body].size().z();
  });
  // Shelves in layers: rows along x, rows stacked along y, a new layer (band) when a row would
  // leave the floor; each layer as tall as its first (tallest) box.
  double x = m, y = m, row = 0;
  for (const Box& b : boxes) {
    const Vec3 size = ext[b.body].size();
    if (!L.bands.empty() && x + size.x() > W - m) {
      x = m;
      y += row + g;
      row = 0;
    }
    if (L.bands.empty() || y + size.y() > D - m) {
      L.bands.emplace_back();
      L.bands.back().height_mm = size.z();
      x = y = m;
      row = 0;
    }
    BedPlacement pp;
    pp.body = b.body;
    pp.copy = b.copy;
    pp.band = static_cast<int>(L.bands.size()) - 1;
    pp.translation = Vec3(x, y, 0) - ext[b.body].lo;
    L.placed.push_back(pp);
    x += size.x() + g;
    row = std::max(row, size.y());
  }
  std::stable_sort(L.placed.begin(), L.placed.end(), [](const BedPlacement& a, const BedPlacement& b) {
    return a.copy != b.copy ? a.copy < b.copy : a.body < b.body;
  });
  for (std::size_t i = 0; i < L.placed.size(); ++i)
    L.bands[L.placed[i].band].placements.push_back(static_cast<int>(i));
  // Layers stacked in order with the gap between them; a new bed when the next one does not fit.
  double z = H;  // forces a first bed
  for (std::size_t b = 0; b < L.bands.size(); ++b) {
    BedBand& band = L.bands[b];
    if (z + band.height_mm > H - m + 0.5 * kTolMm) {
      L.beds.emplace_back();
      z = m;
    }
    band.bed = static_cast<int>(L.beds.size()) - 1;
    band.z0_mm = z;
    z += band.height_mm + g + kTolMm;
    L.beds.back().bands.push_back(static_cast<int>(b));
  }
  for (auto& pp : L.placed) {
    const BedBand& band = L.bands[pp.band];
    pp.bed = band.bed;
    pp.translation.z() += band.z0_mm;
    pp.lo = ext[pp.body].lo + pp.translation;
    pp.hi = ext[pp.body].hi + pp.translation;
  }
  bed_statistics(L);
  L.nest_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  validate_bed(set, L);
  return L;
}

// ---------------------------------------------------------------------------------------------
// Validator: hull prisms recomputed from the parts and the stored matrices (independent of the
// nesting's inflated footprints), distances with exact segment geometry.

void validate_bed(const PartSet& set, const BedLayout& L) {
  UMBRELLA_REQUIRE_AS(Error, L.gap_mm >= 0 && L.margin_mm >= 0, "bed layout: negative gap or margin");
  std::map<std::pair<int, int>, int> count;
  for (const auto& pp : L.placed) {
    UMBRELLA_REQUIRE_AS(Error, pp.body >= 0 && pp.body < static_cast<int>(L.bodies.size()),
                        "bed layout: placement of unknown body ", pp.body);
    ++count[{pp.body, pp.copy}];
  }
  for (std::size_t b = 0; b < L.bodies.size(); ++b)
    for (int c = 1; c <= L.copies; ++c) {
      const auto it = count.find({static_cast<int>(b), c});
      const int n = it == count.end() ? 0 : it->second;
      UMBRELLA_REQUIRE_AS(Error, n == 1, "bed layout: ", L.bodies[b].name, " #", c, " is placed ", n,
                          " times (expected once)");
      count.erase(it);
    }
  UMBRELLA_REQUIRE_AS(Error, count.empty(), "bed layout: ",
                      count.empty() ? std::string() : L.bodies[count.begin()->first.first].name, " #",
                      count.empty() ? 0 : count.begin()->first.second, " is not a copy of the design (",
                      L.copies, " copies)");
  // Every part of the design that should be printed is in exactly one body.
  std::map<std::string, int> in_bodies;
  for (const auto& b : L.bodies)
    for (const auto& n : b.parts) ++in_bodies[n];
  for (const auto& [name, n] : in_bodies)
    UMBRELLA_REQUIRE_AS(Error, n == 1, "bed layout: part ", name, " belongs to ", n, " bodies");
  for (const auto& p : set.parts)
    if (p.kind != PartKind::Spacer)
      UMBRELLA_REQUIRE_AS(Error, in_bodies.count(p.name), "bed layout: part ", p.name, " is not printed");

  const double x0 = L.margin_mm - kTolMm, x1 = L.width_mm - L.margin_mm + kTolMm;
  const double y1 = L.depth_mm - L.margin_mm + kTolMm, z1 = L.height_mm - L.margin_mm + kTolMm;
  std::vector<HullPrism> prisms;
  std::vector<Extent> boxes;
  for (const auto& pp : L.placed) {
    const std::string who = placement_label(L, pp);
    UMBRELLA_REQUIRE_AS(Error, pp.bed >= 0 && pp.bed < static_cast<int>(L.beds.size()), "bed layout: ", who,
                        " is in bed ", pp.bed, " which does not exist");
    UMBRELLA_REQUIRE_AS(
        Error, pp.band >= 0 && pp.band < static_cast<int>(L.bands.size()) && L.bands[pp.band].bed == pp.bed,
        "bed layout: ", who, " is in band ", pp.band, " which is not in its bed ", pp.bed + 1);
    const Mat3& M = pp.matrix;
    UMBRELLA_REQUIRE_AS(Error, (M.transpose() * M - Mat3::Identity()).norm() < 1e-9 && M.determinant() > 0,
                        "bed layout: ", who,
                        ": placement matrix is not a rotation (a mirrored print would be a "
                        "different part)");
    prisms.push_back(placed_hull_prism(set, L, pp));
    Extent e;
    for (const auto& q : prisms.back().hull.points) {
      e.lo = e.lo.cwiseMin(Vec3(q.x(), q.y(), prisms.back().z0));
      e.hi = e.hi.cwiseMax(Vec3(q.x(), q.y(), prisms.back().z1));
    }
    UMBRELLA_REQUIRE_AS(Error,
                        e.lo.x() >= x0 && e.lo.y() >= x0 && e.lo.z() >= x0 && e.hi.x() <= x1 &&
                            e.hi.y() <= y1 && e.hi.z() <= z1,
                        "bed layout: ", who, " leaves the bed minus margin: it spans (", e.lo.x(), ", ",
                        e.lo.y(), ", ", e.lo.z(), ") .. (", e.hi.x(), ", ", e.hi.y(), ", ", e.hi.z(),
                        ") mm in bed ", pp.bed + 1, " of ", L.width_mm, " x ", L.depth_mm, " x ", L.height_mm,
                        " mm");
    boxes.push_back(e);
  }
  const double need = L.gap_mm - kTolMm;
  for (std::size_t i = 0; i < prisms.size(); ++i)
    for (std::size_t j = i + 1; j < prisms.size(); ++j) {
      if (L.placed[i].bed != L.placed[j].bed) continue;
      // Distance of two prisms A×I and B×J: sqrt(d(A,B)² + d(I,J)²); boxes bound it from below.
      const Vec3 box_gap =
          (boxes[i].lo - boxes[j].hi).cwiseMax(boxes[j].lo - boxes[i].hi).cwiseMax(Vec3::Zero());
      if (box_gap.norm() >= need) continue;
      const double dz = box_gap.z();
      const double dxy = poly::distance(prisms[i].hull, prisms[j].hull);
      const double d = std::hypot(dxy, dz);
      UMBRELLA_REQUIRE_AS(Error, d >= need, "bed layout: ", placement_label(L, L.placed[i]), " and ",
                          placement_label(L, L.placed[j]), " are ", d, " mm apart in bed ",
                          L.placed[i].bed + 1, " (gap ", L.gap_mm, " mm)");
    }
}

// ---------------------------------------------------------------------------------------------
// SVG top view

std::string bed_svg(const BedLayout& L, const PartSet& set, int bed) {
  static const char* kColours[] = {"#8fb3d9", "#f2b880", "#9fd39b", "#e59aa8",
                                   "#c3a6e0", "#e8dc8a", "#8ad3cf"};
  const double W = L.width_mm, D = L.depth_mm;
  const BedInfo& B = L.beds.at(bed);
  std::ostringstream o;
  auto pts = [&](const io::Polygon2& p) {
    std::string s;
    for (const auto& q : p.points) s += fmt_num(q.x(), 3) + "," + fmt_num(D - q.y(), 3) + " ";
    return s;
  };
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- umbrella-fab SLS bed top view; units: mm (1 user unit = 1 mm), y axis up in bed coordinates; "
       "footprints are convex hulls of the bodies, one colour per height band -->\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fmt_num(W, 3) << "mm\" height=\""
    << fmt_num(D, 3) << "mm\" viewBox=\"0 0 " << fmt_num(W, 3) << " " << fmt_num(D, 3) << "\">\n"
    << "<title>" << xml_escape(L.design) << " " << xml_escape(L.profile) << ", bed " << bed + 1 << " of "
    << L.beds.size() << ": " << fmt_num(W, 0) << " x " << fmt_num(D, 0) << " x " << fmt_num(L.height_mm, 0)
    << " mm, used height " << fmt_num(B.used_height_mm, 1) << " mm, density "
    << fmt_num(100 * B.density_used, 1) << " % of the used volume, " << fmt_num(100 * B.density_full, 1)
    << " % of the bed</title>\n"
    << "<rect id=\"bed\" x=\"0\" y=\"0\" width=\"" << fmt_num(W, 3) << "\" height=\"" << fmt_num(D, 3)
    << "\" fill=\"#f4f0e8\" stroke=\"black\" stroke-width=\"0.5\"/>\n";
  for (int bi : B.bands) {
    const BedBand& band = L.bands[bi];
    o << "<g id=\"band-" << bi << "\" data-z0=\"" << fmt_num(band.z0_mm, 3) << "\" data-height=\""
      << fmt_num(band.height_mm, 3) << "\">\n";
    const char* colour = kColours[bi % (sizeof kColours / sizeof kColours[0])];
    for (int idx : band.placements) {
      const BedPlacement& pp = L.placed[idx];
      const HullPrism h = placed_hull_prism(set, L, pp);
      const std::string label = placement_label(L, pp);
      o << "<g id=\"" << xml_escape(label) << "\">\n<polygon points=\"" << pts(h.hull) << "\" fill=\""
        << colour << "\" fill-opacity=\"0.6\" stroke=\"#333\" stroke-width=\"0.2\"/>\n";
      // The piece's top plates, so the top view shows what is printed.
      for (const auto& name : L.bodies[pp.body].parts) {
        const Part& p = *set.find(name);
        if (p.kind != PartKind::PlateTop) continue;
        io::Polygon2 q;
        for (const auto& v : p.outline.outer.points)
          q.points.push_back((pp.matrix * p.placement.to_world(v, p.z1) + pp.translation).head<2>());
        o << "<polygon points=\"" << pts(q) << "\" fill=\"none\" stroke=\"#555\" stroke-width=\"0.15\"/>\n";
      }
      Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
      for (const auto& q : h.hull.points) {
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
      }
      const Vec2 c = 0.5 * (lo + hi);
      const double font =
          std::clamp(0.9 * (hi - lo).maxCoeff() / static_cast<double>(label.size()), 1.0, 8.0);
      const bool vertical = (hi - lo).y() > 2 * (hi - lo).x();
      o << "<text x=\"" << fmt_num(c.x(), 3) << "\" y=\"" << fmt_num(D - c.y(), 3) << "\" font-size=\""
        << fmt_num(font, 2)
        << "\" text-anchor=\"middle\" dominant-baseline=\"middle\" font-family=\"sans-serif\"";
      if (vertical)
        o << " transform=\"rotate(-90 " << fmt_num(c.x(), 3) << " " << fmt_num(D - c.y(), 3) << ")\"";
      o << ">" << xml_escape(label) << "</text>\n</g>\n";
    }
    o << "</g>\n";
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace umbrella::fab
