// The core of `bench layout` (issue #7) on a small design: every reported figure is finite and
// consistent, and the layouts beat the shelf baseline computed in the same call. No timing
// assertions (times are only checked to be finite and positive).
#include <gtest/gtest.h>

#include <cmath>

#include "fab_test_designs.hpp"
#include "umbrella/studies/layout_bench.hpp"

namespace umbrella {
namespace {

const core::Design& small_cap() {
  return test::fab_small_cap();
}

void expect_finite_run(const studies::LayoutBenchRun& r, const std::string& container) {
  ASSERT_TRUE(r.ok()) << r.method << ": " << r.error;
  EXPECT_TRUE(std::isfinite(r.seconds) && r.seconds > 0) << r.method;
  EXPECT_TRUE(std::isfinite(r.arrange_seconds) && r.arrange_seconds > 0) << r.method;
  EXPECT_LE(r.arrange_seconds, r.seconds) << r.method;
  EXPECT_GT(r.parts, 0) << r.method;
  EXPECT_GE(r.containers, 1) << r.method;
  ASSERT_EQ(r.per_container.size(), static_cast<std::size_t>(r.containers)) << r.method;
  EXPECT_TRUE(std::isfinite(r.utilisation) && r.utilisation > 0 && r.utilisation <= 1) << r.method;
  int parts = 0;
  for (const auto& c : r.per_container) {
    parts += c.parts;
    EXPECT_TRUE(std::isfinite(c.utilisation) && c.utilisation > 0 && c.utilisation <= 1) << r.method;
    if (container == "sheet") {
      EXPECT_TRUE(std::isfinite(c.pile_utilisation) && c.pile_utilisation >= c.utilisation) << r.method;
    } else {
      EXPECT_TRUE(std::isfinite(c.used_height_mm) && c.used_height_mm > 0) << r.method;
      EXPECT_TRUE(std::isfinite(c.full_density) && c.full_density <= c.utilisation) << r.method;
    }
  }
  EXPECT_EQ(parts, r.parts) << r.method;
}

TEST(FabLayoutBench, SmallCapReportsFiniteFiguresAndBeatsTheShelfBaseline) {
  studies::LayoutBenchOptions o;
  // Sheets small enough that the cap needs several per material: the sheet counts then differ
  // (2 against 3).
  o.sheet.sheet_width_mm = 200;
  o.sheet.sheet_height_mm = 100;
  // A narrow bed: the 62 x 56 mm pieces fit it 2 x 3 when turned by 90° (the arrangement's grid),
  // 1 x 3 as built (the shelf), so the shelf stacks a second layer.
  o.bed.copies = 6;
  o.bed.width_mm = 120;
  o.bed.depth_mm = 200;
  for (const fab::ProcessProfile* prof : {&test::cnc_profile(), &test::sls_profile()}) {
    const studies::LayoutBenchRow row = studies::bench_layout(small_cap(), "cap-small", *prof, o);
    SCOPED_TRACE(prof->name);
    EXPECT_EQ(row.design, "cap-small");
    EXPECT_EQ(row.process, prof->name);
    EXPECT_EQ(row.umbrellas, static_cast<int>(small_cap().umbrellas.size()));
    EXPECT_EQ(row.container, prof->process == fab::Process::Cnc ? "sheet" : "bed");
    EXPECT_TRUE(std::isfinite(row.parts_seconds) && row.parts_seconds > 0);
    expect_finite_run(row.layout, row.container);
    expect_finite_run(row.baseline, row.container);
    EXPECT_EQ(row.layout.parts, row.baseline.parts);
    EXPECT_TRUE(std::isfinite(row.time_ratio) && row.time_ratio > 0);
    EXPECT_TRUE(std::isfinite(row.arrange_time_ratio) && row.arrange_time_ratio > 0);
    EXPECT_NEAR(row.utilisation_ratio, row.layout.utilisation / row.baseline.utilisation, 1e-12);
    EXPECT_GT(row.layout.utilisation, row.baseline.utilisation);
    EXPECT_LE(row.layout.containers, row.baseline.containers);
    std::printf("%s: layout %d %ss, utilisation %.4f (%.3f s); shelf %d, %.4f (%.4f s)\n", prof->name.c_str(),
                row.layout.containers, row.container.c_str(), row.layout.utilisation, row.layout.seconds,
                row.baseline.containers, row.baseline.utilisation, row.baseline.seconds);
  }
}

TEST(FabLayoutBench, ABodyThatFitsNoBedIsRecordedNotThrown) {
  studies::LayoutBenchOptions o;
  o.bed.width_mm = 50;
  o.bed.depth_mm = 50;
  const studies::LayoutBenchRow row = studies::bench_layout(small_cap(), "cap-small", test::sls_profile(), o);
  EXPECT_FALSE(row.layout.ok());
  EXPECT_FALSE(row.baseline.ok());
  EXPECT_TRUE(row.layout.input_error);
  EXPECT_NE(row.layout.error.find("piece"), std::string::npos) << row.layout.error;
  EXPECT_NE(row.baseline.error.find("piece"), std::string::npos) << row.baseline.error;
  EXPECT_TRUE(std::isnan(row.utilisation_ratio));
  EXPECT_TRUE(std::isnan(row.time_ratio));
}

}  // namespace
}  // namespace umbrella
