// The stopping rule of the height optimisation (ConvergenceRule / ConvergenceMonitor, issue 22) on
// synthetic sequences of accepted iterates: which of them stop, when, and with which reason.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "umbrella/core/error.hpp"
#include "umbrella/design/optimization.hpp"

namespace umbrella::design {
namespace {

const double kNoGradient = std::numeric_limits<double>::quiet_NaN();

// The index of the iterate at which the monitor stops (−1: never within n), J_k and dev_k given.
template <class FJ, class FD>
int stop_index(const ConvergenceRule& rule, int n, FJ J, FD dev, std::string* reason = nullptr) {
  ConvergenceMonitor m(rule);
  for (int k = 0; k < n; ++k) {
    const std::string r = m.add(J(k), dev(k), kNoGradient);
    if (!r.empty()) {
      if (reason) *reason = r;
      return k;
    }
  }
  return -1;
}

TEST(ConvergenceMonitor, FlatJAndDeviationStopAfterOneWindow) {
  ConvergenceRule rule;  // window 10, 3 % of J, 1 % of the best deviation
  std::string why;
  EXPECT_EQ(stop_index(
                rule, 50, [](int) { return 1.0; }, [](int) { return 0.003; }, &why),
            10);
  EXPECT_NE(why.find("over the last 10 iterations J fell by 0.00 %"), std::string::npos) << why;
}

TEST(ConvergenceMonitor, SteadyProgressOfJKeepsGoing) {
  ConvergenceRule rule;
  // J falls 0.5 % per iteration: 4.9 % over ten, more than 3 %.
  EXPECT_EQ(stop_index(
                rule, 200, [](int k) { return std::pow(0.995, k); }, [](int) { return 0.003; }),
            -1);
  // 0.2 % per iteration (2 % over ten) stalls.
  EXPECT_EQ(stop_index(
                rule, 200, [](int k) { return std::pow(0.998, k); }, [](int) { return 0.003; }),
            10);
}

// The rule of the fit-power stage and its lead-in (objective_change >= 1): a flat best deviation
// stops the stage though J still falls 2 % per iteration, which the default rule would follow.
TEST(ConvergenceMonitor, DeviationOnlyRuleStopsWhileJStillFalls) {
  ConvergenceRule rule;
  rule.window = 5;
  rule.objective_change = 1.0;
  auto J = [](int k) { return std::pow(0.98, k); };
  auto dev = [](int k) { return k < 3 ? 0.003 - 1e-4 * k : 0.0028; };
  std::string why;
  EXPECT_EQ(stop_index(rule, 100, J, dev, &why), 7);  // flat from iterate 2 on: 2 + 5
  EXPECT_NE(
      why.find("over the last 5 iterations the best max deviation improved by 0.00 % (< 1 %; J fell by"),
      std::string::npos)
      << why;
  ConvergenceRule default_rule;
  EXPECT_EQ(stop_index(default_rule, 100, J, dev), -1);
  // J halving within the window still counts as progress.
  EXPECT_EQ(stop_index(
                rule, 100, [](int k) { return std::pow(0.8, k); }, dev),
            -1);
}

TEST(ConvergenceMonitor, ImprovingShapeKeepsGoingWhileJIsFlat) {
  ConvergenceRule rule;
  // The best max deviation improves 0.5 % per iteration (4.9 % over ten): the shape still improves.
  EXPECT_EQ(stop_index(
                rule, 100, [](int) { return 1.0; }, [](int k) { return 0.01 * std::pow(0.995, k); }),
            -1);
}

TEST(ConvergenceMonitor, OscillatingDeviationCountsItsBestSoFar) {
  ConvergenceRule rule;
  // The dome's pattern: the max deviation oscillates between 0.229 and 0.253 % after it stopped
  // improving, J flat. A rule on the latest values would see ±10 % changes and never stop.
  auto dev = [](int k) { return k < 15 ? 0.01 - 0.0005 * k : (k % 2 ? 0.00253 : 0.00229); };
  // The best deviation last improves at iteration 16 (the first 0.229 %): ten iterations later.
  EXPECT_EQ(stop_index(
                rule, 100, [](int) { return 1.0; }, dev),
            26);
}

TEST(ConvergenceMonitor, ProjectedGradientStopsOnItsOwn) {
  ConvergenceRule rule;
  ConvergenceMonitor m(rule);
  EXPECT_EQ(m.add(10.0, 0.01, 100.0), "");  // the start: the gradient's reference
  EXPECT_EQ(m.add(5.0, 0.005, 1.0), "");    // 1e-2 of the start
  const std::string r = m.add(4.0, 0.004, 0.05);
  EXPECT_NE(r.find("projected gradient"), std::string::npos) << r;
  // A reset starts a new stage: its first gradient is the new reference.
  m.reset();
  EXPECT_EQ(m.add(4.0, 0.004, 0.05), "");
  EXPECT_EQ(m.add(3.0, 0.003, 0.01), "");
}

TEST(ConvergenceMonitor, WindowZeroNeverStops) {
  ConvergenceRule rule;
  rule.window = 0;
  EXPECT_EQ(stop_index(
                rule, 50, [](int) { return 1.0; }, [](int) { return 0.003; }),
            -1);
  ConvergenceMonitor m(rule);
  EXPECT_EQ(m.add(1.0, 0.1, 100.0), "");
  EXPECT_EQ(m.add(1.0, 0.1, 0.0), "");
}

TEST(ConvergenceRule, RejectsBadValues) {
  ConvergenceRule r;
  EXPECT_NO_THROW(r.validate());
  r.window = -1;
  EXPECT_THROW(r.validate(), InvalidInput);
  r = ConvergenceRule{};
  r.objective_change = -0.1;
  EXPECT_THROW(r.validate(), InvalidInput);
  r = ConvergenceRule{};
  r.deviation_change = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(r.validate(), InvalidInput);
  r = ConvergenceRule{};
  r.gradient_ratio = -1;
  EXPECT_THROW(r.validate(), InvalidInput);
  OptimizationOptions o;
  o.convergence.window = -3;
  EXPECT_THROW(o.validate(), InvalidInput);
}

}  // namespace
}  // namespace umbrella::design
