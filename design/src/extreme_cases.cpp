#include "umbrella/design/extreme_cases.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "umbrella/core/error.hpp"
#include "umbrella/design/from_target.hpp"
#include "umbrella/design/sample_surfaces.hpp"

namespace umbrella::design {

const char* to_string(ExtremeOutcome o) {
  switch (o) {
    case ExtremeOutcome::Converged:
      return "converged";
    case ExtremeOutcome::DiagnosedFailure:
      return "diagnosed failure";
    case ExtremeOutcome::Broken:
      return "broken";
  }
  return "?";
}

namespace {

enum class Layout { One, Two, Four, Across };

// Grid placements on a flattened cap (centroid clipping, so cells reach the rim).
DesignOptions layout(Layout l, int cells_across = 0) {
  DesignOptions o;
  o.grid.clip = GridOptions::Clip::Centroid;
  switch (l) {
    case Layout::One:  // one cell centred on the cap
      o.grid.cells_across = 1;
      o.grid.anchor = GridOptions::Anchor::Cell;
      break;
    case Layout::Two:  // the shared edge's midpoint at the centre: two cells on either side of it
      o.grid.cell_size = 400.0;
      o.grid.offset = core::Vec2(-200.0, 0.0);
      break;
    case Layout::Four:  // a centre cell and its three neighbours
      o.grid.cells_across = 2;
      o.grid.anchor = GridOptions::Anchor::Cell;
      break;
    case Layout::Across:
      o.grid.cells_across = cells_across;
      o.grid.anchor = GridOptions::Anchor::Cell;
      break;
  }
  return o;
}

std::function<core::Design()> cap(DesignOptions o, double diameter_mm, double height_ratio, int rings = 16) {
  return [o, diameter_mm, height_ratio, rings] {
    return design_from_target(spherical_cap(diameter_mm, height_ratio, rings), o).design;
  };
}

}  // namespace

std::vector<ExtremeCase> extreme_cases(bool include_large, int edges, int max_iterations) {
  simulate::DeploymentOptions base;
  base.model.edges_per_segment = edges;
  base.newton.max_iterations = max_iterations;
  std::vector<ExtremeCase> cases;
  auto add = [&](std::string name, std::string what, std::function<core::Design()> make,
                 simulate::DeploymentOptions opt, bool expect = true) {
    cases.push_back({std::move(name), std::move(what), std::move(make), std::move(opt), expect, false});
  };

  // --- heights ---
  {
    DesignOptions o = layout(Layout::Four);
    add("heights-near-min", "4 umbrellas within 13 % of the minimum height (the smallest exactly at it)",
        cap(o, 500, 0.3), base);
    o.scale_policy = ScalePolicy::KeepTargetSize;
    add("heights-clamped-to-min",
        "a 200 mm cap at its own size needs less expansion than H_min gives: every umbrella clamped to it",
        cap(o, 200, 0.3), base);
    o = layout(Layout::Four);
    // H_min must exceed s − t = 12 mm (paper eq. (1)); 13 mm leaves the arms nearly vertical
    // even when deployed (σ ≈ 1.1).
    o.params.min_height = 6.5;
    add("min-height-13mm", "H_min = 13 mm, just above s - t = 12 mm: umbrellas barely taller than s",
        cap(o, 500, 0.3), base);
  }
  {
    DesignOptions o = layout(Layout::Four);
    o.scale_policy = ScalePolicy::KeepTargetSize;
    add("very-tall-sigma-19",
        "1200 mm cap at its own size: sigma 17.6 .. 19.5, umbrellas 0.34 .. 0.38 m tall", cap(o, 1200, 0.3),
        base);
  }
  // --- beams ---
  for (double t : {0.5, 10.0}) {
    DesignOptions o = layout(Layout::Four);
    o.params.thickness = t;
    add(str_cat("thickness-", t, "mm"), str_cat("beam and plate thickness ", t, " mm (width 5 mm)"),
        cap(o, 500, 0.3), base);
  }
  for (const auto& [ratio, label] : {std::pair{1e2, "1e2"}, std::pair{1e6, "1e6"}}) {
    simulate::DeploymentOptions opt = base;
    opt.model.plate_stiffness_ratio = ratio;
    // Newton's iteration count grows with the ratio (10: ~120, 1e2: ~230, 1e4: ~1200); at 1e6 the
    // first round does not converge within any practical cap, so a diagnosed failure is accepted
    // and 300 iterations per round are enough to show it.
    const bool stiff = ratio > 1e4;
    if (stiff) opt.newton.max_iterations = std::min(max_iterations, 300);
    add(str_cat("stiffness-ratio-", label),
        str_cat("plate/arm Young's modulus ratio ", label, " (authors: 10)"),
        cap(layout(Layout::Four), 500, 0.3), opt, !stiff);
  }
  // --- target separation (the design's heights are made for it, paper eq. (1)) ---
  for (double f : {2.0, 10.0}) {
    DesignOptions o = layout(Layout::Four);
    o.params.target_spacing_factor = f;
    add(str_cat("separation-", f, "t"), str_cat("target plate separation s = ", f, " t"), cap(o, 500, 0.3),
        base);
  }
  // --- tiny structures ---
  {
    DesignOptions o = layout(Layout::One);
    o.boundary_arms = BoundaryArms::Keep;
    add("single-umbrella", "one umbrella whose boundary arms fold as knees", cap(o, 500, 0.3), base);
    add("single-umbrella-no-arms", "one umbrella without arms: nothing links its plates (must be refused)",
        cap(layout(Layout::One), 500, 0.3), base, false);
    add("two-umbrellas", "two umbrellas joined by one scissor pair", cap(layout(Layout::Two), 500, 0.3),
        base);
  }
  if (include_large) {
    // Minutes at 10 edges per segment: the benchmark only.
    cases.push_back({"deep-cap-sigma-18", "cap of height 0.9 x diameter, 25 umbrellas, sigma 3.9 .. 17.9",
                     cap(layout(Layout::Across, 4), 500, 0.9), base, false, true});
    DesignOptions o = layout(Layout::Across, 15);
    o.grid.anchor = GridOptions::Anchor::Vertex;
    o.grid.clip = GridOptions::Clip::Corners;
    cases.push_back({"hemisphere-350", "the 600 mm hemisphere with 15 cells across (300+ umbrellas)",
                     cap(o, 600, 0.5, 24), base, false, true});
  }
  return cases;
}

ExtremeResult run_extreme_case(const ExtremeCase& c) {
  ExtremeResult r;
  r.name = c.name;
  r.description = c.description;
  r.iteration_cap = c.options.newton.max_iterations;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  try {
    const core::Design d = c.make_design();
    r.umbrellas = static_cast<int>(d.umbrellas.size());
    r.sigma_min = r.height_min_mm = 1e300;
    for (const auto& u : d.umbrellas) {
      r.sigma_min = std::min(r.sigma_min, u.scale_factor);
      r.sigma_max = std::max(r.sigma_max, u.scale_factor);
      r.height_min_mm = std::min(r.height_min_mm, u.top_height + u.bottom_height);
      r.height_max_mm = std::max(r.height_max_mm, u.top_height + u.bottom_height);
    }
    simulate::Model m(d, c.options.model);
    r.dofs = m.num_dofs();
    const simulate::DeploymentReport rep = simulate::deploy(m, c.options);
    r.iterations = rep.newton_iterations;
    r.gradient_norm = rep.gradient_norm;
    r.deviation_max_rel = rep.deviation.max_rel;
    for (const auto& e : rep.energies) r.energy += e.second;
    r.checks = simulate::check_physical(m, rep, c.options.newton.gradient_tolerance);
    std::string failed;
    for (const auto& f : r.checks.failures) failed += (failed.empty() ? "" : "; ") + f;
    if (!r.checks.finite || (!rep.converged && rep.reason.empty())) {
      r.outcome = ExtremeOutcome::Broken;
      r.message = failed.empty() ? "not converged, and no reason given" : failed;
    } else if (rep.converged && r.checks.ok) {
      r.outcome = ExtremeOutcome::Converged;
    } else if (rep.converged) {
      // The solver converged to a state a physical check rejects: diagnosed by the check.
      r.outcome = ExtremeOutcome::DiagnosedFailure;
      r.message = "converged, but " + failed;
    } else {
      // Physical checks of a state the solver gave up on are informative, not a verdict.
      r.outcome = ExtremeOutcome::DiagnosedFailure;
      r.message = str_cat(rep.reason, " (|g| = ", rep.gradient_norm, " after ", rep.newton_iterations,
                          " Newton iterations)");
    }
  } catch (const SolverError& e) {
    r.outcome = ExtremeOutcome::DiagnosedFailure;
    r.error_kind = "SolverError";
    r.message = e.what();
  } catch (const InvalidInput& e) {
    r.outcome = ExtremeOutcome::DiagnosedFailure;
    r.error_kind = "InvalidInput";
    r.message = e.what();
  }
  if (r.sigma_min > 1e299) r.sigma_min = r.height_min_mm = 0;
  if (r.outcome == ExtremeOutcome::DiagnosedFailure && r.message.empty()) r.outcome = ExtremeOutcome::Broken;
  r.wall_time_s = elapsed();
  return r;
}

}  // namespace umbrella::design
