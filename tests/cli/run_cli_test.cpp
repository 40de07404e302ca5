// `run` end to end, as a user meets it: a quick run on a small sample writes every promised
// file (each parsed back), the optimised design deviates less than the initial one, a second
// run skips every stage, a changed setting redoes only the stages it feeds, the report opens
// in a real headless browser without broken pictures or script errors, its 3D view draws the
// structure with software WebGL and loads nothing from the network, and bad input exits 2
// without leaving a run behind.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>

#include "umbrella/core/design_json.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/html_report.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella_test/cli_outcome.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::cli {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

int sh(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int run_cli(const std::string& args, const std::string& log) {
  return test::run_umbrella_fab_logged(args, log);
}

std::string slurp(const std::string& path) {
  return core::read_file_maybe_gzip(path);
}

json read_json(const std::string& path) {
  return json::parse(slurp(path));
}

// Four umbrellas on a shallow spherical cap: a design that deploys and optimises in seconds.
std::string write_small_config(const test::TempDir& tmp) {
  const std::string cfg = tmp.file("small.json");
  std::ofstream(cfg) << R"({"format": "umbrella-fab/run-config", "version": 1,
    "design": {"cells": 2, "anchor": "cell", "clip": "centroid"},
    "optimize": {"quick_max_iterations": 6, "attraction_schedule": [0.01]},
    "analysis": {"quick_modes": 4, "quick_path_intervals": 4}})";
  return cfg;
}

const std::string kTarget = UMBRELLA_SOURCE_DIR "/samples/targets/cap_0.5.obj";

// Every edge of a closed, consistently oriented mesh is used once in each direction.
bool watertight(const core::TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
  for (const auto& [e, n] : directed) {
    if (n != 1) return false;
    const auto back = directed.find({e.second, e.first});
    if (back == directed.end() || back->second != 1) return false;
  }
  return true;
}

std::map<std::string, fs::file_time_type> mtimes(const fs::path& root) {
  std::map<std::string, fs::file_time_type> t;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) t[fs::relative(e.path(), root).string()] = e.last_write_time();
  return t;
}

std::map<std::string, bool> skipped_stages(const std::string& run_json) {
  const json run = read_json(run_json);
  std::map<std::string, bool> s;
  for (const auto& st : run["stages"]) s[st["stage"]] = st["skipped"].get<bool>();
  return s;
}

void expect_no_nan_tokens(const std::string& file) {
  const std::string text = slurp(file);
  static const std::regex bad(R"((^|[^A-Za-z_])(nan|NaN|inf|Infinity)([^A-Za-z_]|$))");
  EXPECT_FALSE(std::regex_search(text, bad)) << file << " contains a NaN/Inf token";
}

// Chromium from Debian (/usr/bin/chromium), headless: loads the page, lets its self-check settle
// and prints the resulting DOM; the self-check marks <html data-images=N data-broken-images=M>.
// Returns {images, broken} and the browser's log.
struct BrowserResult {
  int images = -1, broken = -1;
  std::string log;
};

bool have_browser() {
  if (fs::exists("/usr/bin/chromium")) return true;
  const char* ci = std::getenv("CI");
  if (ci && std::string(ci) == "true")
    ADD_FAILURE() << "CI without /usr/bin/chromium: scripts/install-deps.sh installs it";
  return false;
}

// Headless, software WebGL (SwiftShader), as on a machine without a GPU.
constexpr const char* kBrowserFlags =
    "--headless --no-sandbox --no-first-run --disable-dev-shm-usage --use-angle=swiftshader "
    "--enable-unsafe-swiftshader";

std::string attribute(const std::string& dom, const std::string& name) {
  const std::string key = name + "=\"";
  const std::size_t at = dom.find(key);
  if (at == std::string::npos) return "";
  const std::size_t end = dom.find('"', at + key.size());
  return end == std::string::npos ? "" : dom.substr(at + key.size(), end - at - key.size());
}

BrowserResult open_in_browser(const std::string& url, const test::TempDir& tmp,
                              std::string* dom_out = nullptr) {
  BrowserResult r;
  const std::string dom = tmp.file("dom.html"), log = tmp.file("chromium.log");
  const std::string target = url.rfind("file://", 0) == 0 ? url : "file://" + url;
  // The self-check marks the page once every picture's decode promise has settled; on a loaded
  // machine that can take longer than the virtual-time budget, and the DOM is dumped unmarked.
  // An unmarked dump is retried with a longer budget (a marked one is the answer either way).
  for (int budget_ms : {15000, 60000, 120000}) {
    const int rc = sh("timeout 240 /usr/bin/chromium " + std::string(kBrowserFlags) + " --user-data-dir='" +
                      tmp.file("chromium-profile") +
                      "' --enable-logging=stderr --v=0 --virtual-time-budget=" + std::to_string(budget_ms) +
                      " --dump-dom '" + target + "' >'" + dom + "' 2>'" + log + "'");
    r.log = slurp(log);
    EXPECT_EQ(rc, 0) << r.log;
    const std::string d = slurp(dom);
    if (dom_out) *dom_out = d;
    const std::string images = attribute(d, "data-images"), broken = attribute(d, "data-broken-images");
    if (!images.empty()) r.images = std::stoi(images);
    if (!broken.empty()) r.broken = std::stoi(broken);
    if (!images.empty()) break;
  }
  return r;
}

// An RGB(A) 8-bit PNG as Chromium writes its screenshots: every filter type, CRCs not checked.
struct Screenshot {
  int width = 0, height = 0;
  std::vector<std::array<std::uint8_t, 3>> rgb;
};
std::uint32_t be32(const std::string& s, std::size_t at) {
  return (std::uint32_t(std::uint8_t(s[at])) << 24) | (std::uint32_t(std::uint8_t(s[at + 1])) << 16) |
         (std::uint32_t(std::uint8_t(s[at + 2])) << 8) | std::uint32_t(std::uint8_t(s[at + 3]));
}
Screenshot decode_screenshot(const std::string& png) {
  Screenshot img;
  if (png.size() < 8 || png.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) != 0) {
    ADD_FAILURE() << "not a PNG";
    return img;
  }
  int channels = 0;
  std::string idat;
  for (std::size_t at = 8; at + 12 <= png.size();) {
    const std::uint32_t len = be32(png, at);
    const std::string type = png.substr(at + 4, 4);
    if (type == "IHDR") {
      img.width = static_cast<int>(be32(png, at + 8));
      img.height = static_cast<int>(be32(png, at + 12));
      EXPECT_EQ(png[at + 16], 8) << "bit depth";
      channels = png[at + 17] == 6 ? 4 : png[at + 17] == 2 ? 3 : 0;
      EXPECT_EQ(png[at + 20], 0) << "interlaced";
    } else if (type == "IDAT") {
      idat += png.substr(at + 8, len);
    }
    at += 12 + len;
  }
  if (channels == 0 || img.width <= 0) {
    ADD_FAILURE() << "unsupported PNG colour type";
    return img;
  }
  const std::size_t stride = static_cast<std::size_t>(img.width) * channels;
  std::string raw(img.height * (stride + 1), '\0');
  uLongf n = raw.size();
  EXPECT_EQ(uncompress(reinterpret_cast<Bytef*>(raw.data()), &n, reinterpret_cast<const Bytef*>(idat.data()),
                       idat.size()),
            Z_OK);
  std::vector<std::uint8_t> cur(stride), prev(stride, 0);
  for (int y = 0; y < img.height; ++y) {
    const int filter = raw[y * (stride + 1)];
    for (std::size_t i = 0; i < stride; ++i) {
      const int x = std::uint8_t(raw[y * (stride + 1) + 1 + i]);
      const int a = i >= std::size_t(channels) ? cur[i - channels] : 0, b = prev[i],
                c = i >= std::size_t(channels) ? prev[i - channels] : 0;
      int pred = 0;
      if (filter == 1) pred = a;
      if (filter == 2) pred = b;
      if (filter == 3) pred = (a + b) / 2;
      if (filter == 4) {
        const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
        pred = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      cur[i] = static_cast<std::uint8_t>(x + pred);
    }
    for (int xi = 0; xi < img.width; ++xi)
      img.rgb.push_back({cur[xi * channels], cur[xi * channels + 1], cur[xi * channels + 2]});
    prev = cur;
  }
  return img;
}

Screenshot screenshot(const std::string& url, const std::string& png, const test::TempDir& tmp) {
  const int rc =
      sh("timeout 120 /usr/bin/chromium " + std::string(kBrowserFlags) + " --user-data-dir='" +
         tmp.file("chromium-profile") + "' --window-size=800,600 --hide-scrollbars --screenshot='" + png +
         "' '" + url + "' >/dev/null 2>'" + tmp.file("screenshot.log") + "'");
  EXPECT_EQ(rc, 0) << slurp(tmp.file("screenshot.log"));
  return fs::exists(png) ? decode_screenshot(slurp(png)) : Screenshot{};
}

int non_white(const Screenshot& s) {
  return static_cast<int>(std::count_if(
      s.rgb.begin(), s.rgb.end(), [](const auto& p) { return p[0] < 245 || p[1] < 245 || p[2] < 245; }));
}

// Issue 25: the report's 3D view. The page ran its viewer with WebGL, drew every scene, two
// camera presets give different pictures, a click names the umbrella; it logged nothing and
// loaded nothing but itself; a screenshot of the view alone ("&solo") shows the structure.
// `dom`: the page as check_in_browser left it, opened at "#view3d=iso&check" (every scene drawn
// once, a click on a plate).
void check_3d_view(const std::string& html, const std::string& dom, const test::TempDir& tmp) {
  if (!have_browser()) GTEST_SKIP() << "chromium not installed (scripts/install-deps.sh installs it)";
  const std::string log = slurp(tmp.file("chromium.log"));
  EXPECT_EQ(attribute(dom, "data-view3d"), "webgl") << log;
  const std::string pixels = attribute(dom, "data-view3d-pixels");
  ASSERT_FALSE(pixels.empty()) << "the viewer did not finish: " << log;
  EXPECT_GT(std::stoi(pixels), 2000) << "the canvas is blank";
  const std::string scenes = attribute(dom, "data-view3d-scenes");
  for (const char* scene : {"deviation", "force", "mode", "rest", "path"}) {
    const std::size_t at = scenes.find(std::string(scene) + ":");
    ASSERT_NE(at, std::string::npos) << scene << " not drawn: " << scenes;
    EXPECT_GT(std::stoi(scenes.substr(at + std::string(scene).size() + 1)), 2000) << scene << " is blank";
  }
  // A click shows the umbrella under the pointer by its BOM id, with its heights and forces.
  const std::string picked = attribute(dom, "data-view3d-pick");
  EXPECT_TRUE(std::regex_search(picked, std::regex("U00[0-3]: top height [0-9.]+ mm"))) << picked;
  EXPECT_NE(picked.find("/plate-top: deviation"), std::string::npos) << picked;
  // The page fetched nothing but itself, and the browser blocked no attempt (the page's
  // Content-Security-Policy forbids every network load and Chromium logs each refusal).
  EXPECT_EQ(attribute(dom, "data-view3d-resources"), "0") << "resources fetched by the page";
  EXPECT_EQ(log.find("Refused to"), std::string::npos) << "a blocked network load: " << log;
  EXPECT_EQ(log.find("Content Security Policy"), std::string::npos) << log;

  // Two camera presets draw different pictures (in the page: the canvas read back after each).
  std::smatch m;
  const std::string change = attribute(dom, "data-view3d-camera-change");
  ASSERT_TRUE(std::regex_match(change, m, std::regex(R"(iso/top:(\d+)/(\d+))"))) << change;
  EXPECT_GT(std::stol(m[1]), std::stol(m[2]) / 50) << "the top view looks like the 3/4 view: " << change;

  // What the browser shows: a screenshot of the view alone is mostly not background.
  const Screenshot iso = screenshot("file://" + html + "#view3d=iso&solo", tmp.file("iso.png"), tmp);
  const int area = iso.width * iso.height;
  ASSERT_GT(area, 0);
  EXPECT_GT(non_white(iso), area / 20) << "the 3D view is (nearly) empty: " << tmp.file("iso.png");
  if (const char* keep = std::getenv("UMBRELLA_KEEP_SCREENSHOT"))
    fs::copy_file(tmp.file("iso.png"), keep, fs::copy_options::overwrite_existing);
}

// `dom` (if given) receives the page after its self-checks; `fragment` selects a view ("#view3d=iso").
void check_in_browser(const std::string& html, const test::TempDir& tmp, std::string* dom = nullptr,
                      const std::string& fragment = "") {
  if (!have_browser()) GTEST_SKIP() << "chromium not installed (scripts/install-deps.sh installs it)";
  const BrowserResult r = open_in_browser("file://" + html + fragment, tmp, dom);
  ASSERT_GE(r.images, 0) << "the page's self-check did not run:\n" << r.log;
  EXPECT_GE(r.images, 6) << "pictures in the report";
  EXPECT_EQ(r.broken, 0) << r.log;
  // Console messages of the page appear as "CONSOLE(line)" in Chromium's log.
  EXPECT_EQ(r.log.find("CONSOLE"), std::string::npos) << r.log;
  EXPECT_EQ(r.log.find("Uncaught"), std::string::npos) << r.log;
}

// The browser check itself can fail: a page with an undecodable picture is caught.
TEST(RunCli, BrowserCheckCatchesABrokenPicture) {
  test::TempDir tmp;
  if (!have_browser()) GTEST_SKIP() << "chromium not installed";
  io::HtmlReport page("broken");
  page.png("not a png at all", "bogus", "bogus picture");
  page.svg("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"10\" height=\"10\"/>", "ok", "fine picture");
  page.write(tmp.file("page.html"));
  const BrowserResult r = open_in_browser(tmp.file("page.html"), tmp);
  EXPECT_EQ(r.images, 2) << r.log;
  EXPECT_EQ(r.broken, 1) << r.log;
  EXPECT_NE(r.log.find("CONSOLE"), std::string::npos) << "console.error of the broken picture: " << r.log;
}

TEST(RunCli, QuickRunWritesEveryOutputImprovesTheFitAndResumes) {
  test::TempDir tmp;
  const std::string cfg = write_small_config(tmp), out = tmp.file("out");
  ASSERT_EQ(
      run_cli("run '" + kTarget + "' -o '" + out + "' --config '" + cfg + "' --quick", tmp.file("log1")), 0)
      << slurp(tmp.file("log1"));
  auto f = [&](const std::string& rel) { return (fs::path(out) / rel).string(); };

  // Design: a design file that reads back, its summary, the flat plot.
  const core::Design d = core::read_design(f("design/design.json"));
  EXPECT_EQ(d.umbrellas.size(), 4u);
  EXPECT_EQ(read_json(f("design/summary.json"))["umbrellas"], 4);
  EXPECT_NE(slurp(f("design/flat.svg")).find("</svg>"), std::string::npos);

  // Deployments: state, report, mesh.
  for (const std::string dir : {"preview", "validate"}) {
    const json st = read_json(f(dir + "/deployed.json"));
    EXPECT_EQ(st["format"], "umbrella-fab/deployed");
    EXPECT_EQ(st["units"], "mm");
    const json rep = read_json(f(dir + "/report.json"));
    EXPECT_TRUE(rep["converged"].get<bool>()) << dir;
    const core::TriangleMesh mesh = io::read_triangle_mesh(f(dir + "/deployed.ply"));
    EXPECT_GT(mesh.faces.size(), 100u) << dir;
  }
  // Optimisation: a design with the same topology and new heights, and its report.
  const core::Design opt = core::read_design(f("optimize/design.json"));
  EXPECT_EQ(opt.umbrellas.size(), d.umbrellas.size());
  const json orep = read_json(f("optimize/report.json"));
  EXPECT_GE(orep["iterations"].get<int>(), 1);
  EXPECT_LE(orep["iterations"].get<int>(), 12);  // two stages (ε = 0.1, then 0.01) of at most 6
  EXPECT_EQ(orep["attraction_schedule"], json::array({0.01}));
  EXPECT_EQ(orep["top_heights_mm"].size(), 4u);
  // The re-solves' settings as run (the defaults here) and the split of the rejections.
  EXPECT_EQ(orep["equilibrium_iterations"].get<int>(), 400);
  EXPECT_EQ(orep["max_height_step"].get<double>(), 0.25);
  EXPECT_TRUE(orep["adapt_height_step"].get<bool>());
  EXPECT_LE(orep["failed_equilibria"].get<int>() + orep["step_limit_rejections"].get<int>(),
            orep["rejected_evaluations"].get<int>());

  // The point of the whole run: the optimised design, validated without attraction, fits better.
  const json run = read_json(f("run.json"));
  const double before = run["deviation_initial"]["max_rel"], after = run["deviation_optimized"]["max_rel"];
  EXPECT_GT(before, 0);
  EXPECT_LT(after, before) << "optimised deviation " << after << " vs initial " << before;
  EXPECT_LT(read_json(f("validate/report.json"))["deviation"]["mean_rel"].get<double>(),
            read_json(f("preview/report.json"))["deviation"]["mean_rel"].get<double>());

  // Analysis.
  const json an = read_json(f("validate/analysis.json"));
  EXPECT_EQ(an["plates"]["per_plate"].size(), 8u);
  EXPECT_EQ(an["stiffness"]["nonrigid_modes"], 4);  // quick_modes, besides the six rigid motions
  EXPECT_EQ(an["stiffness"]["rigid_modes"], 6);
  EXPECT_EQ(an["stiffness"]["eigenvalues"].size(), 10u);
  EXPECT_GE(an["deployment_path"]["samples"].size(), 5u);
  EXPECT_NE(slurp(f("validate/path.svg")).find("</svg>"), std::string::npos);

  // The default objective has the plate-force term (issue 18), and the spacer check of the
  // validated state is in validate/spacers.json, run.json and report.html.
  EXPECT_EQ(orep["objective"], "fit,energy,force");
  EXPECT_GT(orep["weights"]["force"].get<double>(), 0);
  EXPECT_EQ(run["objective"], "fit,energy,force");
  const json sc = read_json(f("validate/spacers.json"));
  EXPECT_EQ(sc["format"], "umbrella-fab/spacer-check");
  ASSERT_EQ(sc["spacers"].size(), 4u);
  int lost = 0;
  for (const auto& s : sc["spacers"]) {
    EXPECT_GT(s["post_length_mm"].get<double>(), 0);
    EXPECT_LT(s["post_length_mm"].get<double>(), s["spacing_mm"].get<double>());
    lost += !s["contact"].get<bool>();
  }
  EXPECT_EQ(sc["lost_contact"], lost);
  EXPECT_EQ(sc["holds"].get<bool>(), sc["converged"].get<bool>() && lost == 0 && sc["in_basin"].get<bool>());
  EXPECT_EQ(run["spacer_check"]["holds"], sc["holds"]);
  EXPECT_NE(slurp(f("report.html")).find("Spacer check (the actuators replaced by the spacers"),
            std::string::npos);

  // The deployment plan to the optimiser's released equilibrium (issue 18): its files, its summary
  // in run.json and its section in report.html.
  const json released = read_json(f("optimize/released.json"));
  EXPECT_EQ(released["format"], "umbrella-fab/deployed");
  const json plan = read_json(f("plan/plan.json"));
  EXPECT_EQ(plan["format"], "umbrella-fab/plan");
  EXPECT_EQ(run["plan"]["procedure"], plan["procedure"]["name"]);
  EXPECT_EQ(run["plan"]["reaches_target"], plan["reaches_target"]);
  EXPECT_GE(plan["tried"].size(), 1u);
  EXPECT_EQ(read_json(f("plan/final.json"))["format"], "umbrella-fab/deployed");
  EXPECT_NE(slurp(f("plan/supports.csv")).find("# units: mm"), std::string::npos);
  EXPECT_NE(slurp(f("report.html")).find("Deployment plan"), std::string::npos);
  // The validation deploys by the plan and says so (issue 18 item 5): the same procedure,
  // re-simulated from plan.json alone, ends where the plan's own simulation did.
  const json vrep = read_json(f("validate/report.json"));
  EXPECT_EQ(vrep["procedure"]["name"], plan["procedure"]["name"]);
  EXPECT_EQ(vrep["procedure"]["source"], "plan/plan.json");
  EXPECT_NEAR(vrep["deviation"]["max_rel"].get<double>(), plan["final"]["deviation"]["max_rel"].get<double>(),
              1e-6);
  EXPECT_NE(run["deviation_optimized_procedure"].get<std::string>().find(
                "deployed from rest by the plan: " + plan["procedure"]["name"].get<std::string>()),
            std::string::npos);
  EXPECT_NE(slurp(f("report.html")).find("optimised design validated by"), std::string::npos);
  // The census of the built design's equilibria from rest: the state built by the plan is one of
  // them, the target one, and the report says whether the design is multistable.
  const json census = read_json(f("validate/equilibria.json"));
  ASSERT_GE(census["equilibria"].size(), 1u);
  ASSERT_TRUE(census["target"].is_number());
  const auto& tgt = census["equilibria"][census["target"].get<int>()];
  EXPECT_NE(std::find(tgt["procedures"].begin(), tgt["procedures"].end(), json("given state")),
            tgt["procedures"].end());
  EXPECT_EQ(run["equilibria"]["multistable"], census["multistable"]);
  EXPECT_EQ(run["equilibria"]["equilibria"], census["equilibria"].size());
  EXPECT_NE(slurp(f("report.html")).find("Equilibria from rest"), std::string::npos);
  EXPECT_NE(
      slurp(f("report.html"))
          .find(census["multistable"].get<bool>() ? "The design is MULTISTABLE" : "The design is monostable"),
      std::string::npos);
  // A picture per step in plan/ and in the report; the plan's order in the BOM and the assembly map.
  ASSERT_GE(plan["pictures"]["files"].size(), 1u);
  for (const auto& pic : plan["pictures"]["files"])
    EXPECT_EQ(slurp(f("plan/" + pic["file"].get<std::string>())).substr(1, 3), "PNG");
  EXPECT_NE(slurp(f("report.html")).find("The structure at the end of each step"), std::string::npos);
  EXPECT_NE(slurp(f("report.html")).find("the builder&#39;s checklist, in order"), std::string::npos);
  EXPECT_EQ(read_json(f("fab/bom.json"))["deployment"]["procedure"], plan["procedure"]["name"]);
  EXPECT_NE(slurp(f("fab/bom.csv")).find(",plan_step\n"), std::string::npos);
  EXPECT_NE(slurp(f("fab/bom-assembly.csv")).find(",top_spacer_step,bottom_spacer_step\n"),
            std::string::npos);

  // Fabrication: STEP in mm with every part, watertight STLs, BOM, export report, layout.
  const std::string step = slurp(f("fab/umbrella.step"));
  EXPECT_EQ(step.rfind("ISO-10303-21;", 0), 0u);
  EXPECT_NE(step.find("END-ISO-10303-21;"), std::string::npos);
  EXPECT_NE(step.find(".MILLI."), std::string::npos) << "STEP length unit is mm";
  EXPECT_NE(step.find("U000/plate-top"), std::string::npos);
  const core::TriangleMesh stl = io::read_triangle_mesh(f("fab/umbrella.stl"));
  EXPECT_GT(stl.faces.size(), 100u);
  const core::TriangleMesh spacers = io::read_triangle_mesh(f("fab/spacers.stl"));
  EXPECT_GT(spacers.faces.size(), 0u);
  EXPECT_TRUE(watertight(stl)) << "the printed piece must be closed and consistently oriented";
  EXPECT_TRUE(watertight(spacers));
  const json ex = read_json(f("fab/export.json"));
  EXPECT_GT(ex["parts"].get<int>(), 8);
  const std::string bom = slurp(f("fab/bom.csv"));
  EXPECT_GE(std::count(bom.begin(), bom.end(), '\n'), ex["parts"].get<long>());
  EXPECT_EQ(read_json(f("fab/bom.json"))["units"], "mm");
  EXPECT_EQ(read_json(f("layout/bed.json"))["units"], "mm");
  EXPECT_TRUE(fs::exists(f("layout/bed01.stl")));
  EXPECT_GT(io::read_triangle_mesh(f("layout/bed01.stl")).faces.size(), stl.faces.size() / 2);

  // Report: self-contained (no network), every section present; no NaN anywhere.
  const std::string html = slurp(f("report.html"));
  for (const char* section : {"Summary", "Deviation from the target", "Flattened surface",
                              "Height optimisation", "Plate forces", "Energy along the deployment path",
                              "Lowest stiffness modes", "Bill of materials", "Layout", "Settings and run"})
    EXPECT_NE(html.find(section), std::string::npos) << section;
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("href=\"http"), std::string::npos);
  EXPECT_TRUE(fs::exists(f("report/deployed-initial.png")));
  EXPECT_EQ(slurp(f("report/deployed-optimized.png")).substr(1, 3), "PNG");
  // (motion.json's numbers are base64 float32, where "nan" can be a run of letters; its reader
  // checks every coordinate.)
  for (const auto& e : fs::recursive_directory_iterator(out))
    if (e.is_regular_file() && (e.path().extension() == ".json" || e.path().extension() == ".csv") &&
        e.path().filename() != "motion.json")
      expect_no_nan_tokens(e.path().string());

  // Browser check of the report, and of its 3D view.
  EXPECT_NE(html.find("3D view"), std::string::npos);
  const json motion = read_json(f("validate/motion.json"));
  EXPECT_EQ(motion["units"], "mm");
  EXPECT_EQ(motion["path"].size(), an["deployment_path"]["samples"].size());
  EXPECT_EQ(motion["modes"].size(), 4u) << "every non-rigid mode";
  std::string dom;
  check_in_browser(f("report.html"), tmp, &dom, "#view3d=iso&check");
  check_3d_view(f("report.html"), dom, tmp);

  // Resume: nothing is redone, no file is touched.
  const auto t1 = mtimes(out);
  ASSERT_EQ(
      run_cli("run '" + kTarget + "' -o '" + out + "' --config '" + cfg + "' --quick", tmp.file("log2")), 0)
      << slurp(tmp.file("log2"));
  const auto s2 = skipped_stages(f("run.json"));
  EXPECT_EQ(s2.size(), 9u);
  for (const auto& [stage, skipped] : s2) EXPECT_TRUE(skipped) << stage << " re-ran although nothing changed";
  auto t2 = mtimes(out);
  t2.erase("run.json");
  for (const auto& [file, t] : t2) EXPECT_EQ(t, t1.at(file)) << file;

  // A changed analysis setting redoes the analysis and the report only.
  std::ofstream(cfg) << R"({"design": {"cells": 2, "anchor": "cell", "clip": "centroid"},
    "optimize": {"quick_max_iterations": 6, "attraction_schedule": [0.01]},
    "analysis": {"quick_modes": 5, "quick_path_intervals": 4}})";
  ASSERT_EQ(
      run_cli("run '" + kTarget + "' -o '" + out + "' --config '" + cfg + "' --quick", tmp.file("log3")), 0)
      << slurp(tmp.file("log3"));
  const auto s3 = skipped_stages(f("run.json"));
  EXPECT_EQ(s3.size(), 9u);
  for (const auto& [stage, skipped] : s3)
    EXPECT_EQ(skipped, stage != "analyze" && stage != "report") << stage;
  EXPECT_EQ(read_json(f("validate/analysis.json"))["stiffness"]["nonrigid_modes"], 5);
}

// The small design's settings with `extra` merged in (one more top-level section). Fit and energy
// only: these tests are about how the run handles its stages, and in 3 iterations the force term's
// first line search on this cap fails (every trial equilibrium runs out of iterations), which would
// leave the heights unchanged.
std::string small_config_with(const test::TempDir& tmp, const std::string& extra) {
  const std::string cfg = tmp.file("config.json");
  std::ofstream(cfg) << R"({"format": "umbrella-fab/run-config", "version": 1,
    "design": {"cells": 2, "anchor": "cell", "clip": "centroid"},
    "optimize": {"quick_max_iterations": 3, "objective": "fit,energy"},
    "analysis": {"quick_modes": 2, "quick_path_intervals": 2}, )"
                     << extra << "}";
  return cfg;
}

std::map<std::string, json> stages_by_name(const std::string& run_json) {
  const json run = read_json(run_json);  // kept: a range over read_json(...)["stages"] would dangle
  std::map<std::string, json> s;
  for (const auto& st : run["stages"]) s[st["stage"].get<std::string>()] = st;
  return s;
}

// Issue 21: the preview is information. One that does not converge is recorded (its figures
// marked, the reason in report.html) and the run goes on: the optimisation deploys the design
// itself, and the run succeeds. Messages on stderr only.
// The README's main job on the bundled sample (issue 18's "Done when"): the dome's plan is every
// spacer at once, and the design a builder gets by it has no plate in tension, spacers that hold
// and a deviation of at most 1.3 % (measured 1.24 %).
TEST(RunCli, BundledSampleIsBuiltFromRestByATrivialPlanWithNoPlateInTension) {
  test::TempDir tmp;
  const std::string out = tmp.file("dome");
  ASSERT_EQ(run_cli("run '" UMBRELLA_SOURCE_DIR "/samples/targets/hemisphere.obj' -o '" + out +
                        "' --config '" UMBRELLA_SOURCE_DIR "/samples/run/dome.json' --quick",
                    tmp.file("log")),
            0)
      << slurp(tmp.file("log"));
  const json run = read_json(out + "/run.json");
  EXPECT_EQ(run["plan"]["procedure"], "all at once");
  EXPECT_TRUE(run["plan"]["reaches_target"].get<bool>());
  EXPECT_EQ(run["plan"]["supports"], 0);
  EXPECT_LE(run["deviation_optimized"]["max_rel"].get<double>(), 0.013);
  EXPECT_EQ(read_json(out + "/validate/report.json")["procedure"]["name"], "all at once");
  EXPECT_EQ(read_json(out + "/validate/analysis.json")["plates"]["tensile_count"], 0);
  EXPECT_TRUE(run["spacer_check"]["holds"].get<bool>());
}

// optimize.reachable (issue 18 item 3): the rounds reach run.json and report.html, the design
// written is the selected round's, and the plan stage starts from its equilibrium.
TEST(RunCli, ReachableRoundsAreSummarisedAndTheirDesignIsTheOneWritten) {
  test::TempDir tmp;
  const std::string cfg = tmp.file("reach.json"), out = tmp.file("out");
  std::ofstream(cfg) << R"({"format": "umbrella-fab/run-config", "version": 1,
    "design": {"cells": 2, "anchor": "cell", "clip": "centroid"},
    "optimize": {"quick_max_iterations": 6, "reachable": true, "reachable_every": 4, "reachable_rounds": 2},
    "analysis": {"quick_modes": 4, "quick_path_intervals": 4}})";
  ASSERT_EQ(run_cli("run '" + kTarget + "' -o '" + out + "' --config '" + cfg + "' --quick", tmp.file("log")),
            0)
      << slurp(tmp.file("log"));
  const json run = read_json(out + "/run.json");
  const json opt = read_json(out + "/optimize/report.json");
  ASSERT_TRUE(opt.contains("reachable"));
  const json& r = opt["reachable"];
  const int k = r["selected_round"].get<int>();
  ASSERT_GE(k, 0);
  EXPECT_EQ(run["reachable"]["selected_round"], k);
  EXPECT_EQ(run["reachable"]["rounds"], r["rounds"].size());
  EXPECT_EQ(run["reachable"]["procedure"], r["reachable"]["procedure"]);
  // The design written carries the selected round's heights.
  const core::Design d = core::read_design(out + "/optimize/design.json");
  const auto top = r["rounds"][k]["top_mm"].get<std::vector<double>>();
  ASSERT_EQ(top.size(), d.umbrellas.size());
  for (std::size_t u = 0; u < top.size(); ++u) EXPECT_NEAR(d.umbrellas[u].top_height, top[u], 1e-6) << u;
  // Built from rest by the plan, it lands where the rounds said.
  EXPECT_NEAR(read_json(out + "/validate/report.json")["deviation"]["max_rel"].get<double>(),
              r["reachable"]["deviation"]["max_rel"].get<double>(), 1e-4);
  const std::string html = slurp(out + "/report.html");
  EXPECT_NE(html.find("Optimised for the state reached from rest"), std::string::npos);
  EXPECT_NE(html.find("reachable.rounds"), std::string::npos);
}

TEST(RunCli, APreviewThatDoesNotConvergeIsReportedAndTheRunGoesOn) {
  test::TempDir tmp;
  const std::string cfg = small_config_with(tmp, R"("preview": {"max_iterations": 1})");
  const std::string out = tmp.file("out"), log = tmp.file("stderr");
  auto f = [&](const std::string& rel) { return (fs::path(out) / rel).string(); };
  const int code = sh("'" + std::string(UMBRELLA_CLI) + "' run '" + kTarget + "' -o '" + out +
                      "' --config '" + cfg + "' --quick >'" + tmp.file("stdout") + "' 2>'" + log + "'");
  ASSERT_EQ(code, 0) << slurp(log);
  EXPECT_EQ(slurp(tmp.file("stdout")), "");
  EXPECT_NE(slurp(log).find("[warning] [preview] did not converge"), std::string::npos) << slurp(log);

  EXPECT_FALSE(read_json(f("preview/report.json"))["converged"].get<bool>());
  EXPECT_FALSE(read_json(f("preview/deployed.json"))["converged"].get<bool>());
  EXPECT_NE(read_json(f("optimize/report.json"))["start"].get<std::string>().find("preview did not converge"),
            std::string::npos);
  EXPECT_TRUE(read_json(f("validate/report.json"))["converged"].get<bool>());
  const auto stages = stages_by_name(f("run.json"));
  EXPECT_EQ(stages.at("preview")["status"], "not converged");
  EXPECT_NE(stages.at("preview")["message"].get<std::string>().find("iteration limit"), std::string::npos);
  for (const char* s : {"design", "optimize", "validate", "analyze", "export", "layout", "report"})
    EXPECT_EQ(stages.at(s)["status"], "ran") << s;
  EXPECT_EQ(read_json(f("run.json"))["exit_code"], 0);

  const std::string html = slurp(f("report.html"));
  EXPECT_NE(html.find("The preview deployment of the initial design did not converge"), std::string::npos);
  EXPECT_NE(html.find("(not converged)"), std::string::npos) << "the preview's figures are marked";
  EXPECT_NE(html.find("NOT CONVERGED"), std::string::npos) << "the preview's picture is marked";
  EXPECT_NE(html.find("Lowest stiffness modes"), std::string::npos);
}

// The authors' saddle target (the target surface stored in data/reference/saddle_5t.json.gz,
// its lengths relative to the bounding-box diagonal), written as an OBJ in mm: the paper's second
// showcase shape, a negative-curvature surface whose release creeps along a soft mode (issue 17).
std::string write_reference_saddle_obj(const test::TempDir& tmp) {
  const json ref = read_json(std::string(UMBRELLA_DATA_DIR) + "/saddle_5t.json.gz");
  const double diagonal = ref["bbox_diagonal"].get<double>();
  const std::string path = tmp.file("saddle.obj");
  std::ofstream obj(path);
  obj << "# target surface of data/reference/saddle_5t.json.gz, mm\n";
  for (const auto& v : ref["target_v"])
    obj << "v " << diagonal * v[0].get<double>() << ' ' << diagonal * v[1].get<double>() << ' '
        << diagonal * v[2].get<double>() << '\n';
  for (const auto& f : ref["target_f"])
    obj << "f " << f[0].get<int>() + 1 << ' ' << f[1].get<int>() + 1 << ' ' << f[2].get<int>() + 1 << '\n';
  return path;
}

// `run --quick` on the saddle target with the defaults: every stage converges (it used to stop at
// the preview's final check after 404 Newton iterations, exit 3).
TEST(RunCli, QuickRunOnTheReferenceSaddleTargetConverges) {
  test::TempDir tmp;
  const std::string target = write_reference_saddle_obj(tmp);
  const std::string out = tmp.file("out"), log = tmp.file("stderr");
  auto f = [&](const std::string& rel) { return (fs::path(out) / rel).string(); };
  // 15 optimisation iterations (the quick budget before the force term was on by default, 50 now):
  // the test is about convergence of every stage, and 50 cost a minute.
  const std::string cfg = tmp.file("saddle.json");
  std::ofstream(cfg) << R"({"optimize": {"quick_max_iterations": 15}})";
  const int code = sh("'" + std::string(UMBRELLA_CLI) + "' run '" + target + "' -o '" + out + "' --config '" +
                      cfg + "' --quick >'" + tmp.file("stdout") + "' 2>'" + log + "'");
  ASSERT_EQ(code, 0) << slurp(log);
  EXPECT_EQ(slurp(tmp.file("stdout")), "");
  EXPECT_EQ(slurp(log).find("did not converge"), std::string::npos) << slurp(log);
  EXPECT_TRUE(read_json(f("preview/report.json"))["converged"].get<bool>());
  EXPECT_TRUE(read_json(f("validate/report.json"))["converged"].get<bool>());
  const auto stages = stages_by_name(f("run.json"));
  for (const char* s : {"design", "preview", "optimize", "validate", "analyze", "export", "layout", "report"})
    EXPECT_EQ(stages.at(s)["status"], "ran") << s;
  // The plan ran; whether it reaches the optimised equilibrium is information (reported).
  const std::string plan = stages.at("plan")["status"];
  EXPECT_TRUE(plan == "ran" || plan == "not converged") << plan;
  EXPECT_EQ(read_json(f("run.json"))["exit_code"], 0);
}

// A multistable design can be optimised towards one equilibrium and deploy from rest into another
// that deviates more than the initial design (the authors' saddle: 1.06 % tracked, 16.9 % from rest,
// 14.1 % initially). The run then warns, and report.html says so before any figure. Made here by
// giving the recorded preview a better deviation than the validated design has.
TEST(RunCli, AnOptimisedDesignWorseThanTheInitialOneIsFlagged) {
  test::TempDir tmp;
  const std::string cfg = small_config_with(tmp, R"("preview": {"max_iterations": 0})");
  const std::string out = tmp.file("out"), log = tmp.file("stderr");
  auto f = [&](const std::string& rel) { return (fs::path(out) / rel).string(); };
  const std::string cmd = "'" + std::string(UMBRELLA_CLI) + "' run '" + kTarget + "' -o '" + out +
                          "' --config '" + cfg + "' --quick >'" + tmp.file("stdout") + "' 2>'" + log + "'";
  ASSERT_EQ(sh(cmd), 0) << slurp(log);
  const std::string kNote = "The optimised design, deployed from rest, deviates more than the initial design";
  ASSERT_LT(read_json(f("run.json"))["deviation_optimized"]["max_rel"].get<double>(),
            read_json(f("run.json"))["deviation_initial"]["max_rel"].get<double>());
  EXPECT_EQ(read_json(f("run.json"))["objective"], "fit,energy");
  EXPECT_EQ(slurp(f("report.html")).find(kNote), std::string::npos) << "an improved design is not flagged";

  json preview = read_json(f("preview/report.json"));
  preview["deviation"]["max_rel"] = 1e-3;
  std::ofstream(f("preview/report.json")) << preview.dump();
  ASSERT_EQ(sh(cmd), 0) << slurp(log);
  EXPECT_NE(slurp(log).find(
                "[warning] the optimised design, deployed from rest, deviates more than the initial one"),
            std::string::npos)
      << slurp(log);
  EXPECT_EQ(slurp(tmp.file("stdout")), "");
  const std::string html = slurp(f("report.html"));
  EXPECT_NE(html.find(kNote), std::string::npos);
  EXPECT_NE(html.find("the design is multistable"), std::string::npos);
  EXPECT_NE(html.find("optimize --reachable"), std::string::npos);  // what to do about it
}

// A stage whose own result would be wrong stops the run with its exit code, and report.html is
// still written with what ran.
TEST(RunCli, AFailingStageStopsTheRunWithItsCodeAndTheReportSaysWhatRan) {
  test::TempDir tmp;
  const std::string cfg = small_config_with(tmp, R"("deploy": {"max_iterations": 1})");
  const std::string out = tmp.file("out");
  auto f = [&](const std::string& rel) { return (fs::path(out) / rel).string(); };
  EXPECT_EQ(run_cli("run '" + kTarget + "' -o '" + out + "' --config '" + cfg + "' --quick", tmp.file("log")),
            3)
      << slurp(tmp.file("log"));
  const auto stages = stages_by_name(f("run.json"));
  EXPECT_EQ(stages.at("design")["status"], "ran");
  EXPECT_EQ(stages.at("preview")["status"], "not converged");
  EXPECT_EQ(stages.at("optimize")["status"], "failed");
  EXPECT_EQ(stages.at("optimize")["exit_code"], 3);
  for (const char* s : {"validate", "analyze", "export", "layout"})
    EXPECT_EQ(stages.at(s)["status"], "not run") << s;
  EXPECT_EQ(stages.at("report")["status"], "ran");
  EXPECT_EQ(read_json(f("run.json"))["exit_code"], 3);
  EXPECT_FALSE(fs::exists(f("optimize/design.json")));

  const std::string html = slurp(f("report.html"));
  EXPECT_NE(html.find("Stage optimize failed"), std::string::npos);
  EXPECT_NE(html.find("does not deploy"), std::string::npos) << "the reason is shown";
  EXPECT_NE(html.find("not run"), std::string::npos);
  EXPECT_NE(html.find("Deviation from the target"), std::string::npos) << "the preview ran";
  EXPECT_EQ(html.find("Lowest stiffness modes"), std::string::npos) << "the analysis did not run";
  EXPECT_EQ(html.find("Bill of materials"), std::string::npos);
}

TEST(RunCli, BadInputExitsWith2AndNamesTheProblem) {
  test::TempDir tmp;
  const std::string out = tmp.file("out");
  EXPECT_EQ(run_cli("run '" + tmp.file("missing.obj") + "' -o '" + out + "'", tmp.file("log")), 2);
  EXPECT_NE(slurp(tmp.file("log")).find("missing.obj"), std::string::npos);

  // A run config that is refused (exit 2) before any work, with `message` in the log.
  const std::string cfg = tmp.file("bad.json");
  auto expect_refused = [&](const std::string& config, const std::string& message) {
    std::ofstream(cfg, std::ios::trunc) << config;
    EXPECT_EQ(run_cli("run '" + kTarget + "' -o '" + out + "' --config '" + cfg + "'", tmp.file("log")), 2)
        << config;
    EXPECT_NE(slurp(tmp.file("log")).find(message), std::string::npos) << config << "\n"
                                                                       << slurp(tmp.file("log"));
  };
  expect_refused(R"({"design": {"cels": 3}})", "design.cels");
  expect_refused(R"({"deploy": {"subdivisions": "ten"}})", "deploy.subdivisions");
  expect_refused(R"({"deploy": {"tolerance": -1}})", "deploy.tolerance must be in (0, 1)");
  expect_refused(R"({"deploy": {"continuation": "quick"}})",
                 "deploy.continuation must be \"authors\" or \"fast\", got \"quick\"");
  expect_refused(R"({"optimize": {"attraction_schedule": [1e-3, 0]}})",
                 "optimize.attraction_schedule[1]: expected a number > 0, got 0");
  expect_refused(R"({"optimize": {"fit_power": 3}})",
                 "optimize.fit_power/fit_power_weight/lead_in_window/fit_power_window/coarse_tolerance/"
                 "polish_iterations: optimize: the fit power must be 2 (off) or lie in [4, 32], got 3");
  expect_refused(R"({"optimize": {"lead_in_window": -1}})",
                 "optimize: the lead-in window must lie in [0, 100000], got -1");
  expect_refused(R"({"optimize": {"equilibrium_iterations": 0}})",
                 "optimize.equilibrium_iterations must lie in [1, 100000], got 0");
  expect_refused(R"({"optimize": {"max_height_step": -1}})", "optimize.max_height_step must lie in [0, 100]");
  expect_refused(R"({"optimize": {"adapt_height_step": 1}})", "optimize.adapt_height_step");
  expect_refused(R"({"optimize": {"lead_in_subdivisions": 5}})",
                 "optimize.lead_in_subdivisions needs a last stage on the full model");

  EXPECT_EQ(run_cli("run '" + kTarget + "' -o '" + out + "' --objective fit,stress", tmp.file("log")), 2);
  EXPECT_NE(slurp(tmp.file("log")).find("--objective: \"stress\" is not one of fit, energy, force"),
            std::string::npos)
      << slurp(tmp.file("log"));

  // A closed surface is refused by the design stage with the design checks' message.
  const std::string closed = tmp.file("tetra.obj");
  std::ofstream(closed) << "v 0 0 0\nv 100 0 0\nv 0 100 0\nv 0 0 100\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";
  EXPECT_EQ(run_cli("run '" + closed + "' -o '" + out + "'", tmp.file("log")), 2);
  EXPECT_NE(slurp(tmp.file("log")).find("closed"), std::string::npos) << slurp(tmp.file("log"));
  EXPECT_FALSE(fs::exists(fs::path(out) / "run.json"));
  EXPECT_FALSE(fs::exists(fs::path(out) / "design" / "design.json"));

  // A batch list with a missing design: the others still run, the exit code reports the failure.
  const std::string list = tmp.file("designs.txt");
  std::ofstream(list) << "# one per line\n" << tmp.file("nope.obj") << "\n";
  EXPECT_EQ(run_cli("run --batch '" + list + "' -o '" + out + "'", tmp.file("log")), 2);
}

}  // namespace
}  // namespace umbrella::cli
