// Stability at the extremes (issue 9): every case of design::extreme_cases either converges to a
// state that passes the physical checks (finite energy, small gradient, no collapsed or folded
// edges, hinges within bounds, no inverted or overlapping plates, finite deviation) or fails
// with a diagnosed error; never NaN, never unbounded (each Newton round is capped). The cases
// run with 5 edges per segment to stay fast; `umbrella-fab bench extremes` runs them at the
// default resolution, plus a 300+ umbrella design.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "umbrella/design/extreme_cases.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/simulate/deployed_state.hpp"
#include "umbrella/simulate/physical_checks.hpp"

namespace umbrella::design {
namespace {

const std::vector<ExtremeCase>& cases() {
  static const std::vector<ExtremeCase> c = extreme_cases(false, 5, 1000);
  return c;
}

class Extremes : public ::testing::TestWithParam<std::size_t> {};

TEST_P(Extremes, ConvergesAndPassesItsChecksOrSaysWhyNot) {
  const ExtremeCase& c = cases()[GetParam()];
  const ExtremeResult r = run_extreme_case(c);
  SCOPED_TRACE(c.name + ": " + c.description);
  ASSERT_NE(r.outcome, ExtremeOutcome::Broken) << r.message;
  EXPECT_TRUE(std::isfinite(r.energy));
  EXPECT_TRUE(std::isfinite(r.gradient_norm));
  EXPECT_TRUE(std::isfinite(r.deviation_max_rel));
  if (c.expect_convergence) {
    EXPECT_STREQ(to_string(r.outcome), "converged") << r.message;
    EXPECT_TRUE(r.checks.ok);
    EXPECT_LE(r.gradient_norm, c.options.newton.gradient_tolerance);
    EXPECT_GT(r.checks.min_edge_ratio, 0.5);
    EXPECT_EQ(r.checks.inverted_umbrellas, 0);
  } else if (r.outcome == ExtremeOutcome::DiagnosedFailure) {
    EXPECT_FALSE(r.message.empty());
  }
  if (c.name == "single-umbrella-no-arms") {
    EXPECT_EQ(r.error_kind, "InvalidInput");
    EXPECT_NE(r.message.find("no arms"), std::string::npos) << r.message;
  }
  std::cout << "  " << c.name << ": " << to_string(r.outcome) << ", " << r.umbrellas << " umbrellas, "
            << r.dofs << " DoFs, " << r.iterations << " iterations, " << r.wall_time_s << " s, |g| "
            << r.gradient_norm << ", deviation " << r.deviation_max_rel
            << (r.message.empty() ? "" : "; " + r.message) << "\n";
}

std::string case_name(const ::testing::TestParamInfo<std::size_t>& info) {
  std::string n = cases()[info.param].name;
  for (char& ch : n)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(Cases, Extremes, ::testing::Range<std::size_t>(0, cases().size()), case_name);

TEST(ExtremesSet, CoversTheIssueList) {
  std::vector<std::string> names;
  for (const auto& c : cases()) names.push_back(c.name);
  for (const char* n : {"heights-near-min", "min-height-13mm", "very-tall-sigma-19", "thickness-0.5mm",
                        "thickness-10mm", "stiffness-ratio-1e2", "stiffness-ratio-1e6", "separation-2t",
                        "separation-10t", "single-umbrella", "two-umbrellas"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  for (const auto& c : cases()) EXPECT_FALSE(c.large) << c.name << " belongs to the benchmark only";
  const auto with_large = extreme_cases(true);
  ASSERT_FALSE(with_large.empty());
  EXPECT_TRUE(with_large.back().large);
  EXPECT_EQ(with_large.back().name, "hemisphere-350");
}

TEST(ExtremesSet, TallCasesAreTall) {
  // The issue asks for scale factors above 17, as the authors' largest spherical cap.
  const auto all = extreme_cases(true, 5);
  for (const char* name : {"very-tall-sigma-19", "deep-cap-sigma-18"}) {
    const auto it =
        std::find_if(all.begin(), all.end(), [&](const ExtremeCase& c) { return c.name == name; });
    ASSERT_NE(it, all.end());
    double sigma = 0;
    for (const auto& u : it->make_design().umbrellas) sigma = std::max(sigma, u.scale_factor);
    EXPECT_GT(sigma, 17.0) << name;
  }
}

// A deliberately broken state must be caught by the checks (the checks themselves work).
TEST(PhysicalChecks, CatchNaNsCollapsedEdgesAndMissingReasons) {
  const auto it = std::find_if(cases().begin(), cases().end(),
                               [](const ExtremeCase& c) { return c.name == "two-umbrellas"; });
  ASSERT_NE(it, cases().end());
  simulate::Model m(it->make_design(), it->options.model);
  simulate::DeploymentReport rep;
  rep.converged = true;
  rep.energies = {{"rod_elastic", 0.0}};
  EXPECT_TRUE(simulate::check_physical(m, rep, 1e-8).ok) << "the rest state is a valid state";
  rep.converged = false;
  rep.reason = "";
  EXPECT_FALSE(simulate::check_physical(m, rep, 1e-8).ok);
  rep.reason = "iteration limit reached";
  rep.energies = {{"rod_elastic", std::nan("")}};
  const auto nan_check = simulate::check_physical(m, rep, 1e-8);
  EXPECT_FALSE(nan_check.ok);
  EXPECT_FALSE(nan_check.finite);
  rep.energies = {{"rod_elastic", 0.0}};
  // Squash the first free vertex of segment 0 onto its neighbour's position: a zero-length edge.
  Eigen::VectorXd x = m.x();
  const auto geom = m.rod_geometry();
  x.segment<3>(m.segments()[0].dof) = geom.vertices[0][1];
  m.set_x(x);
  const auto squashed = simulate::check_physical(m, rep, 1e-8);
  EXPECT_FALSE(squashed.ok);
  EXPECT_LT(squashed.min_edge_ratio, 0.5);
  // A NaN in the state never reaches a file: the JSON writer refuses it.
  x[0] = std::nan("");
  m.set_x(x);
  EXPECT_FALSE(simulate::check_physical(m, rep, 1e-8).finite);
  EXPECT_FALSE(
      io::find_non_finite(simulate::deployed_state_to_json(m, simulate::DeploymentOptions{})).empty());
}

}  // namespace
}  // namespace umbrella::design
