// `umbrella-fab bench accuracy` (accuracy_study.hpp).
#include "umbrella/studies/accuracy_study.hpp"

#include <spdlog/spdlog.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/html_report.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/simulate/deployment.hpp"
#include "umbrella/studies/optimize_study.hpp"

namespace umbrella::studies {
namespace {
namespace fs = std::filesystem;

struct Config {
  std::string name, group;
  int subdivisions = 10;
  double tolerance = 1e-8;
  simulate::DeploymentMode mode = simulate::DeploymentMode::Direct;
  int staged_steps = 8;
  std::vector<double> weights{1e-3, 1e-2, 1e-1, 1.0};
  double beta = 1e-6;
  simulate::HessianMetric metric = simulate::HessianMetric::Full;
  bool escape = true;
  bool fast = false;  ///< simulate::use_fast_continuation
};

struct Outcome {
  Config config;
  bool converged = false;
  std::string reason;
  int iterations = 0, dofs = 0;
  double seconds = 0, deviation_max = 0;
  std::vector<core::Vec3> joints_mm;
  double joint_error_rel = 0, deviation_error_rel = 0;
  bool on_front = false;
};

std::string config_label(const Config& c) {
  std::ostringstream s;
  s << "n=" << c.subdivisions << " tol=" << c.tolerance << ' ';
  if (c.mode == simulate::DeploymentMode::Staged)
    s << "staged " << c.staged_steps;
  else
    s << (c.weights.size() == 1 ? "one-shot" : "direct " + std::to_string(c.weights.size()) + " rounds");
  if (c.beta != 1e-6) s << " beta=" << c.beta;
  if (c.metric != simulate::HessianMetric::Full) s << " metric=lumped";
  if (!c.escape) s << " no-escape";
  if (c.fast) s << " fast";
  return s.str();
}

// One factor at a time around the default (the authors' settings), plus the finest reference.
std::vector<Config> study_configs(int finest, bool quick) {
  std::vector<Config> out;
  auto add = [&](const std::string& group, auto edit) {
    Config c;
    edit(c);
    c.group = group;
    c.name = config_label(c);
    if (std::none_of(out.begin(), out.end(), [&](const Config& o) { return o.name == c.name; }))
      out.push_back(c);
  };
  add("default", [](Config&) {});
  const std::vector<int> subdiv = quick ? std::vector<int>{5, 8, 12} : std::vector<int>{5, 6, 8, 12, 16};
  for (int n : subdiv)
    if (n <= finest) add("subdivisions", [n](Config& c) { c.subdivisions = n; });
  const std::vector<double> tols =
      quick ? std::vector<double>{1e-3, 1e-5} : std::vector<double>{1e-3, 1e-4, 1e-5, 1e-6, 1e-10};
  for (double t : tols) add("tolerance", [t](Config& c) { c.tolerance = t; });
  add("mode", [](Config& c) { c.weights = {1.0}; });
  for (int s : quick ? std::vector<int>{4} : std::vector<int>{4, 8, 16})
    add("mode", [s](Config& c) {
      c.mode = simulate::DeploymentMode::Staged;
      c.staged_steps = s;
    });
  add("hessian", [](Config& c) { c.beta = 1e-3; });
  add("hessian", [](Config& c) { c.metric = simulate::HessianMetric::Lumped; });
  if (!quick) add("hessian", [](Config& c) { c.escape = false; });
  add("continuation", [](Config& c) { c.fast = true; });
  add("continuation", [](Config& c) {
    c.fast = true;
    c.tolerance = 1e-6;
  });
  add("combined", [](Config& c) {
    c.subdivisions = 5;
    c.tolerance = 1e-5;
  });
  add("combined", [](Config& c) {
    c.subdivisions = 8;
    c.tolerance = 1e-6;
  });
  return out;
}

Outcome deploy_config(const core::Design& d, const Config& c) {
  simulate::DeploymentOptions opt;
  opt.model.edges_per_segment = c.subdivisions;
  opt.newton.gradient_tolerance = c.tolerance;
  opt.newton.beta = c.beta;
  opt.newton.negative_curvature_escape = c.escape;
  opt.newton.metric = c.metric;
  opt.mode = c.mode;
  opt.staged_steps = c.staged_steps;
  opt.weights = c.weights;
  if (c.fast) simulate::use_fast_continuation(opt);
  Outcome o;
  o.config = c;
  simulate::Model m(d, opt.model);
  o.dofs = m.num_dofs();
  const simulate::DeploymentReport r = simulate::deploy(m, opt);
  o.converged = r.converged;
  o.reason = r.reason;
  o.iterations = r.newton_iterations;
  o.seconds = r.wall_time_s;
  o.deviation_max = r.deviation.max_rel;
  o.joints_mm = simulate::joint_positions_mm(m);
  return o;
}

// Non-dominated points of (time, error): sorted by time, a point is on the front when its error
// is below every faster point's error. Times are wall times: run the study on a quiet machine.
void mark_pareto_front(std::vector<Outcome>& rows) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (rows[i].converged) idx.push_back(i);
  std::sort(idx.begin(), idx.end(), [&](auto a, auto b) { return rows[a].seconds < rows[b].seconds; });
  double best = 1e300;
  for (auto i : idx)
    // A point must improve on every faster one by more than the noise of the error measure
    // (0.1 %; equal errors from different settings are ties, and the faster one wins).
    if (rows[i].joint_error_rel < best * (1 - 1e-3)) {
      rows[i].on_front = true;
      best = rows[i].joint_error_rel;
    }
}

std::string num(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

// Log-log scatter: x = seconds, y = joint error (floored at 1e-12 of the diagonal so exact
// agreement stays on the plot).
std::string pareto_svg(const std::vector<Outcome>& rows, const std::string& title) {
  constexpr double kFloor = 1e-12;
  const int w = 820, h = 520, left = 80, right = 260, top = 40, bottom = 60;
  double tx0 = 1e300, tx1 = -1e300, ey0 = 1e300, ey1 = -1e300;
  for (const auto& r : rows) {
    if (!r.converged) continue;
    tx0 = std::min(tx0, r.seconds);
    tx1 = std::max(tx1, r.seconds);
    const double e = std::max(kFloor, r.joint_error_rel);
    ey0 = std::min(ey0, e);
    ey1 = std::max(ey1, e);
  }
  UMBRELLA_REQUIRE(tx1 >= tx0, "accuracy plot: no converged configuration");
  const double lx0 = std::floor(std::log10(tx0)), lx1 = std::max(lx0 + 1, std::ceil(std::log10(tx1)));
  const double ly0 = std::floor(std::log10(ey0)), ly1 = std::max(ly0 + 1, std::ceil(std::log10(ey1)));
  auto X = [&](double t) { return left + (std::log10(t) - lx0) / (lx1 - lx0) * (w - left - right); };
  auto Y = [&](double e) {
    return top + (ly1 - std::log10(std::max(kFloor, e))) / (ly1 - ly0) * (h - top - bottom);
  };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"0 0 "
    << w << ' ' << h << "\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"11\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"" << left
    << "\" y=\"22\" font-size=\"14\">" << io::html_escape(title) << "</text>\n";
  for (double lx = lx0; lx <= lx1; ++lx)
    s << "<line x1=\"" << X(std::pow(10, lx)) << "\" y1=\"" << top << "\" x2=\"" << X(std::pow(10, lx))
      << "\" y2=\"" << h - bottom << "\" stroke=\"#ddd\"/><text x=\"" << X(std::pow(10, lx)) << "\" y=\""
      << h - bottom + 16 << "\" text-anchor=\"middle\">" << num(std::pow(10, lx)) << " s</text>\n";
  for (double ly = ly0; ly <= ly1; ++ly)
    s << "<line x1=\"" << left << "\" y1=\"" << Y(std::pow(10, ly)) << "\" x2=\"" << w - right << "\" y2=\""
      << Y(std::pow(10, ly)) << "\" stroke=\"#ddd\"/><text x=\"" << left - 6 << "\" y=\""
      << Y(std::pow(10, ly)) + 4 << "\" text-anchor=\"end\">1e" << static_cast<int>(ly) << "</text>\n";
  std::vector<const Outcome*> front;
  for (const auto& r : rows)
    if (r.on_front) front.push_back(&r);
  std::sort(front.begin(), front.end(), [](auto a, auto b) { return a->seconds < b->seconds; });
  s << "<polyline fill=\"none\" stroke=\"#d62728\" stroke-width=\"1.5\" points=\"";
  for (const auto* r : front) s << X(r->seconds) << ',' << Y(r->joint_error_rel) << ' ';
  s << "\"/>\n";
  int legend = 0;
  for (const auto& r : rows) {
    if (!r.converged) continue;
    const double x = X(r.seconds), y = Y(r.joint_error_rel);
    const char* colour = r.config.group == "default" ? "#000000" : r.on_front ? "#d62728" : "#31688e";
    ++legend;
    s << "<circle cx=\"" << x << "\" cy=\"" << y << "\" r=\"4\" fill=\"" << colour << "\"/>\n"
      << "<text x=\"" << x + 6 << "\" y=\"" << y - 4 << "\" font-size=\"9\">" << legend << "</text>\n"
      << "<text x=\"" << w - right + 12 << "\" y=\"" << top + 12 * legend << "\" font-size=\"9\" fill=\""
      << colour << "\">" << legend << ": " << io::html_escape(r.config.name) << "</text>\n";
  }
  s << "<text x=\"" << (left + w - right) / 2 << "\" y=\"" << h - 18
    << "\" text-anchor=\"middle\">wall time of the deployment (log)</text>\n"
    << "<text transform=\"translate(18," << (top + h - bottom) / 2
    << ") rotate(-90)\" text-anchor=\"middle\">max joint displacement / bbox diagonal (log)</text>\n"
    << "<text x=\"" << left << "\" y=\"" << h - 4
    << "\" font-size=\"9\">red: Pareto front; black: the default; blue: dominated</text>\n</svg>\n";
  return s.str();
}

}  // namespace

StudyStatus run_accuracy_study(const AccuracyStudyOptions& o, const core::Design& d) {
  fs::create_directories(o.out);
  Config ref;
  ref.subdivisions = o.finest;
  ref.tolerance = o.finest_tolerance;
  ref.group = "reference";
  ref.name = config_label(ref);
  spdlog::info("reference: {} ({} umbrellas)", ref.name, d.umbrellas.size());
  const Outcome reference = deploy_config(d, ref);
  if (!reference.converged)
    throw SolverError(str_cat("bench accuracy: the reference solution (", ref.name,
                              ") did not converge: ", reference.reason));
  const double diag = d.target_bbox_diagonal();
  std::vector<Outcome> rows;
  const auto configs = study_configs(o.finest, o.quick);
  for (std::size_t i = 0; i < configs.size(); ++i) {
    Outcome r = deploy_config(d, configs[i]);
    if (r.converged) {
      double worst = 0;
      for (std::size_t j = 0; j < r.joints_mm.size(); ++j)
        worst = std::max(worst, (r.joints_mm[j] - reference.joints_mm[j]).norm());
      r.joint_error_rel = worst / diag;
      r.deviation_error_rel = std::abs(r.deviation_max - reference.deviation_max);
    }
    spdlog::info(
        "[{}/{}] {}: {} in {:.2f} s, {} Newton iterations, joint error {:.2e}, deviation error {:.2e}", i + 1,
        configs.size(), r.config.name, r.converged ? "converged" : "NOT converged", r.seconds, r.iterations,
        r.joint_error_rel, r.deviation_error_rel);
    rows.push_back(std::move(r));
  }
  // The first run of a process pays for warming caches and the allocator: the default is run
  // again at the end and its faster time is the baseline of every ratio.
  {
    const Outcome again = deploy_config(d, configs.front());
    spdlog::info("default again: {:.2f} s (first run {:.2f} s)", again.seconds, rows.front().seconds);
    rows.front().seconds = std::min(rows.front().seconds, again.seconds);
  }
  mark_pareto_front(rows);
  const double t_default = rows.front().seconds;

  nlohmann::json list = nlohmann::json::array();
  std::ostringstream csv, md;
  csv << "# units: seconds; errors relative to the target bbox diagonal (" << diag
      << " mm); time ratio vs the default run in this process\n"
      << "config,group,subdivisions,tolerance,mode,staged_steps,rounds,beta,escape,metric,converged,dofs,"
         "newton_"
         "iterations,seconds,time_ratio,joint_error_rel,deviation_error_rel,deviation_max_rel,pareto\n";
  md << "# Deployment speed/accuracy study: " << fs::path(o.design).filename().string() << "\n\n"
     << d.umbrellas.size() << " umbrellas. Reference: " << ref.name << " (" << reference.dofs << " DoFs, "
     << num(reference.seconds) << " s, deviation max " << num(100 * reference.deviation_max, 4)
     << " %). Errors are relative to the target diagonal (" << num(diag, 5)
     << " mm); time ratio against the default in the same process.\n\n"
     << "| # | configuration | DoFs | Newton its | time (s) | × default | max joint error | deviation "
        "error | "
        "front |\n|---|---|---|---|---|---|---|---|---|\n";
  int k = 0;
  for (const auto& r : rows) {
    const auto& c = r.config;
    const std::string mode = c.mode == simulate::DeploymentMode::Staged ? "staged" : "direct";
    csv << '"' << c.name << "\"," << c.group << ',' << c.subdivisions << ',' << c.tolerance << ',' << mode
        << ',' << c.staged_steps << ',' << c.weights.size() << ',' << c.beta << ',' << (c.escape ? 1 : 0)
        << ',' << (c.metric == simulate::HessianMetric::Full ? "full" : "lumped") << ','
        << (r.converged ? 1 : 0) << ',' << r.dofs << ',' << r.iterations << ',' << r.seconds << ','
        << r.seconds / t_default << ',' << r.joint_error_rel << ',' << r.deviation_error_rel << ','
        << r.deviation_max << ',' << (r.on_front ? 1 : 0) << '\n';
    md << "| " << ++k << " | " << c.name << (c.group == "default" ? " (default)" : "") << " | " << r.dofs
       << " | " << r.iterations << " | " << num(r.seconds) << " | " << num(r.seconds / t_default) << " | "
       << (r.converged ? num(r.joint_error_rel, 2) : "not converged") << " | "
       << (r.converged ? num(r.deviation_error_rel, 2) : "-") << " | " << (r.on_front ? "yes" : "") << " |\n";
    list.push_back({{"config", c.name},
                    {"group", c.group},
                    {"subdivisions", c.subdivisions},
                    {"tolerance", c.tolerance},
                    {"mode", mode},
                    {"staged_steps", c.staged_steps},
                    {"rounds", c.weights.size()},
                    {"beta", c.beta},
                    {"negative_curvature_escape", c.escape},
                    {"hessian_metric", c.metric == simulate::HessianMetric::Full ? "full" : "lumped"},
                    {"converged", r.converged},
                    {"reason", r.reason},
                    {"dofs", r.dofs},
                    {"newton_iterations", r.iterations},
                    {"seconds", r.seconds},
                    {"time_ratio", r.seconds / t_default},
                    {"joint_error_rel", r.joint_error_rel},
                    {"deviation_error_rel", r.deviation_error_rel},
                    {"deviation_max_rel", r.deviation_max},
                    {"pareto", r.on_front}});
  }
  const bool default_on_front = rows.front().on_front;
  md << "\nThe default is " << (default_on_front ? "on" : "NOT on")
     << " the measured Pareto front (error against time, lower left is better).\n";
  const std::string base = (fs::path(o.out) / "accuracy").string();
  nlohmann::json front_list = nlohmann::json::array();
  if (o.optimization_front) {
    const Config& def = configs.front();
    const std::vector<OptimizationFrontPoint> front =
        optimization_front(d, def.subdivisions, o.optimization_only);
    std::ostringstream fcsv;
    fcsv << "# the design optimisation's speed/accuracy front; deviations relative to the target bbox "
            "diagonal ("
         << diag
         << " mm), times s, deployments = CPU time over one from-rest deployment of the optimised design\n"
         << "config,error,iterations,seconds,deployments,validated,deviation_from_rest_max_rel,on_front\n";
    md << "\n## The design optimisation's speed/accuracy front\n\nEach row optimises the heights (fit + "
          "energy, two heights, L-BFGS; `bench optimize`'s configurations) from the default deployment ("
       << def.subdivisions
       << " edges per segment), then deploys the optimised design from rest on that model (tolerance 1e-8, "
          "final check) and measures its max deviation. Cost: the optimisation's time over that "
          "deployment's, "
          "CPU seconds in this process. *Front*: no other row is both cheaper and closer.\n\n"
       << "| configuration | its | time (s) | × deployment | max deviation from rest | front |\n"
       << "|---|---|---|---|---|---|\n";
    for (const auto& p : front) {
      fcsv << csv_quote(p.config) << ',' << csv_quote(p.error) << ',' << p.iterations << ',' << p.seconds
           << ',' << p.deployments << ',' << (p.validated ? 1 : 0) << ',' << p.deviation_from_rest << ','
           << (p.on_front ? 1 : 0) << '\n';
      if (p.error.empty())
        md << "| " << p.config << " | " << p.iterations << " | " << num(p.seconds) << " | "
           << num(p.deployments) << " | "
           << (p.validated ? num(100 * p.deviation_from_rest, 4) + " %" : "not converged") << " | "
           << (p.on_front ? "yes" : "") << " |\n";
      else
        md << "| " << p.config << " | error: " << md_escape(p.error) << " | | | | |\n";
      front_list.push_back({{"config", p.config},
                            {"error", p.error},
                            {"iterations", p.iterations},
                            {"seconds", p.seconds},
                            {"deployments", p.deployments},
                            {"validated", p.validated},
                            {"deviation_from_rest_max_rel", p.deviation_from_rest},
                            {"on_front", p.on_front}});
    }
    core::write_file_atomically((fs::path(o.out) / "optimization-front.csv").string(),
                                [&](std::ostream& os) { os << fcsv.str(); });
  }
  core::write_file_atomically(base + ".csv", [&](std::ostream& os) { os << csv.str(); });
  core::write_file_atomically(base + ".md", [&](std::ostream& os) { os << md.str(); });
  const std::string svg = pareto_svg(rows, "speed vs accuracy: " + fs::path(o.design).filename().string());
  core::write_file_atomically(base + ".svg", [&](std::ostream& os) { os << svg; });
  io::write_json(base + ".json", {{"format", "umbrella-fab/bench-accuracy"},
                                  {"version", 1},
                                  {"units", "mm"},
                                  {"design", o.design},
                                  {"umbrellas", d.umbrellas.size()},
                                  {"bbox_diagonal_mm", diag},
                                  {"reference",
                                   {{"config", ref.name},
                                    {"dofs", reference.dofs},
                                    {"seconds", reference.seconds},
                                    {"deviation_max_rel", reference.deviation_max}}},
                                  {"default_on_front", default_on_front},
                                  {"rows", list},
                                  {"optimization_front", front_list}});
  spdlog::info("wrote {}.csv/.svg/.md/.json; default {} the Pareto front", base,
               default_on_front ? "on" : "not on");
  return StudyStatus::Ok;
}

}  // namespace umbrella::studies
