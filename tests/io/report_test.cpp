// Report building blocks: the rasteriser draws what is in front, PNG bytes decode back to the
// same pixels (inflated with zlib, CRCs checked), base64 matches RFC 4648's vectors, the HTML
// page escapes text and embeds pictures, charts refuse non-finite values; the 3D view carries
// three.js and its data inside the page and refuses an inconsistent scene.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "umbrella/core/error.hpp"
#include "umbrella/io/html_report.hpp"
#include "umbrella/io/raster.hpp"
#include "umbrella/io/view3d.hpp"
#include "umbrella_test/png.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::io {
namespace {
using test::decode_png;

core::TriangleMesh quad(double z, double half) {
  core::TriangleMesh m;
  m.vertices = {{-half, -half, z}, {half, -half, z}, {half, half, z}, {-half, half, z}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(Raster, TheNearerSurfaceHidesTheFartherOneAndTheBackgroundStaysWhite) {
  // A large red square at z = 0 and a small blue one at z = 1 seen from straight above.
  core::TriangleMesh m = quad(0, 1);
  const core::TriangleMesh top = quad(1, 0.3);
  for (const auto& f : top.faces) m.faces.push_back({f[0] + 4, f[1] + 4, f[2] + 4});
  m.vertices.insert(m.vertices.end(), top.vertices.begin(), top.vertices.end());
  std::vector<Rgb> c(4, Rgb{255, 0, 0});
  c.resize(8, Rgb{0, 0, 255});
  RenderOptions o;
  o.width_px = o.height_px = 100;
  o.elevation_deg = 90;
  const Image img = render_mesh(m, c, o);
  const Rgb centre = img.at(50, 50), side = img.at(20, 50), corner = img.at(1, 1);
  EXPECT_GT(centre.b, 150);
  EXPECT_LT(centre.r, 10);
  EXPECT_GT(side.r, 150);
  EXPECT_LT(side.b, 10);
  EXPECT_EQ(corner.r, 255);  // the margin is background
  EXPECT_EQ(corner.g, 255);
  // The same picture from below: now the big square is in front everywhere.
  o.elevation_deg = -90;
  const Image below = render_mesh(m, c, o);
  EXPECT_GT(below.at(50, 50).r, 150);
  EXPECT_LT(below.at(50, 50).b, 10);
}

TEST(Raster, FramePointsKeepOneScaleAcrossASequenceOfPictures) {
  // The square alone fills the picture; fitted to a frame twice its size it covers about a
  // quarter of it, centred on the frame's centre.
  const core::TriangleMesh m = quad(0, 1);
  const std::vector<Rgb> c(4, Rgb{255, 0, 0});
  RenderOptions o;
  o.width_px = o.height_px = 100;
  o.elevation_deg = 90;
  auto red_pixels = [](const Image& img) {
    int n = 0;
    for (const Rgb& q : img.pixels) n += q.r > 150 && q.g < 100;
    return n;
  };
  const int alone = red_pixels(render_mesh(m, c, o));
  o.frame_points = {core::Vec3(-2, -2, 0), core::Vec3(2, 2, 0)};
  const Image framed = render_mesh(m, c, o);
  EXPECT_GT(alone, 8000);
  EXPECT_NEAR(red_pixels(framed), alone / 4.0, alone * 0.03);
  o.frame_points.push_back(core::Vec3(std::nan(""), 0, 0));
  EXPECT_THROW(render_mesh(m, c, o), InvalidInput);
}

TEST(Raster, PngRoundTripsEveryPixel) {
  Image img;
  img.width = 37;
  img.height = 11;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      img.pixels.push_back({std::uint8_t(7 * x), std::uint8_t(23 * y), std::uint8_t(x * y)});
  const auto back = decode_png(encode_png(img));
  ASSERT_EQ(back.width, img.width);
  ASSERT_EQ(back.height, img.height);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) {
    EXPECT_EQ(back.pixels[i].r, img.pixels[i].r);
    EXPECT_EQ(back.pixels[i].g, img.pixels[i].g);
    EXPECT_EQ(back.pixels[i].b, img.pixels[i].b);
  }
}

TEST(Raster, BadInputIsRefused) {
  const core::TriangleMesh m = quad(0, 1);
  EXPECT_THROW(render_mesh(m, std::vector<Rgb>(3), RenderOptions{}), InvalidInput);
  EXPECT_THROW(render_mesh(core::TriangleMesh{}, {}, RenderOptions{}), InvalidInput);
  core::TriangleMesh nan = m;
  nan.vertices[1].x() = std::nan("");
  EXPECT_THROW(render_mesh(nan, std::vector<Rgb>(4), RenderOptions{}), InvalidInput);
  RenderOptions o;
  o.width_px = 0;
  EXPECT_THROW(render_mesh(m, std::vector<Rgb>(4), o), InvalidInput);
  EXPECT_THROW(encode_png(Image{}), InvalidInput);
}

TEST(Raster, ViridisRunsFromPurpleToYellowAndClamps) {
  EXPECT_EQ(viridis(0).r, 0x44);
  EXPECT_EQ(viridis(0).b, 0x54);
  EXPECT_EQ(viridis(1).r, 0xfd);
  EXPECT_EQ(viridis(1).g, 0xe7);
  EXPECT_EQ(viridis(-3).r, viridis(0).r);
  EXPECT_EQ(viridis(7).g, viridis(1).g);
  EXPECT_EQ(viridis(std::nan("")).r, viridis(0).r);
}

TEST(Base64, MatchesTheRfcVectors) {
  EXPECT_EQ(base64(""), "");
  EXPECT_EQ(base64("f"), "Zg==");
  EXPECT_EQ(base64("fo"), "Zm8=");
  EXPECT_EQ(base64("foo"), "Zm9v");
  EXPECT_EQ(base64("foob"), "Zm9vYg==");
  EXPECT_EQ(base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64("foobar"), "Zm9vYmFy");
}

TEST(HtmlReport, EscapesTextEmbedsPicturesAndWritesAtomically) {
  test::TempDir tmp;
  HtmlReport r("a <b> & \"c\"");
  r.heading("Deviation & fit");
  r.paragraph("x < y");
  r.key_values({{"max", "1.5"}});
  r.table({"a", "b"}, {{"1", "<2>"}});
  r.svg(colorbar_svg(0, 10, "mm"), "bar", "colour bar");
  const std::string h = r.html();
  EXPECT_NE(h.find("a &lt;b&gt; &amp; &quot;c&quot;"), std::string::npos);
  EXPECT_NE(h.find("x &lt; y"), std::string::npos);
  EXPECT_NE(h.find("&lt;2&gt;"), std::string::npos);
  EXPECT_NE(h.find("src=\"data:image/svg+xml;base64,"), std::string::npos);
  EXPECT_NE(h.find("href=\"#deviation-fit-0\""), std::string::npos);
  EXPECT_NE(h.find("data-broken-images"), std::string::npos);
  r.write(tmp.file("r.html"));
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"r.html"});
  EXPECT_THROW(r.png("", "empty", "empty"), InvalidInput);
}

TEST(Base64, DecodesWhatItEncodesAndRefusesGarbage) {
  std::string all;
  for (int i = 0; i < 256; ++i) all.push_back(static_cast<char>(i));
  for (std::size_t n : {0u, 1u, 2u, 3u, 4u, 100u, 256u})
    EXPECT_EQ(base64_decode(base64(all.substr(0, n))), all.substr(0, n));
  EXPECT_EQ(base64_decode("Zm9vYg=="), "foob");
  EXPECT_THROW(base64_decode("Zm9"), InvalidInput);       // not a multiple of 4
  EXPECT_THROW(base64_decode("Zm9v!mE="), InvalidInput);  // outside the alphabet
  EXPECT_THROW(base64_decode("Zm=vYmE="), InvalidInput);  // padding in the middle
}

// Two beams of three points, one plate (a triangle), moved up by 10 mm when deployed.
View3dScene small_scene() {
  View3dScene s;
  s.points = 7;
  s.beam_sizes = {3, 3};
  s.beam_umbrella = {0, 0};
  s.beam_is_plate = {false, true};
  const std::vector<float> rest = {0, 0, 0, 50, 0, 0, 100, 0, 0, 0, 50, 0, 50, 50, 0, 100, 50, 0, 50, 25, 0};
  s.rest.xyz = rest;
  s.deployed.xyz = rest;
  for (std::size_t i = 2; i < rest.size(); i += 3) s.deployed.xyz[i] += 10;
  s.path = {s.rest, s.deployed};
  s.path.front().deployment_fraction = 0;
  s.modes.push_back({"mode 7", std::vector<float>(21, 0.5f)});
  s.point_deviation_mm = std::vector<float>(7, 1.5f);
  s.deviation_max_mm = 2;
  View3dScene::Plate p;
  p.id = "U000/plate-top";
  p.umbrella = 0;
  p.centre = 6;
  p.triangles = {{0, 2, 6}};
  p.compressive_n = -0.5;
  s.plates = {p};
  s.umbrellas = {{"U000", 40, 35, 0, -1}};
  s.target.vertices = {{0, 0, 5}, {100, 0, 5}, {0, 100, 5}};
  s.target.faces = {{0, 1, 2}};
  return s;
}

TEST(View3d, ThePageCarriesThreeJsAndItsDataAndLoadsNothing) {
  HtmlReport r("3d");
  r.view3d(small_scene());
  const std::string h = r.html();
  EXPECT_NE(h.find("Content-Security-Policy"), std::string::npos);
  EXPECT_NE(h.find("default-src 'none'"), std::string::npos);
  EXPECT_NE(h.find("OrbitControls"), std::string::npos) << "the controls are inlined";
  EXPECT_NE(h.find("WebGLRenderer"), std::string::npos) << "three.js is inlined";
  EXPECT_GT(h.size(), 800000u) << "three.min.js (about 0.85 MB) is in the page";
  EXPECT_NE(h.find("id=\"view3d-data\""), std::string::npos);
  EXPECT_NE(h.find("U000/plate-top"), std::string::npos);
  // Nothing that a browser would fetch: no src/href to another place, no module import.
  for (const char* ref :
       {"src=\"http", "src='http", "href=\"http", "href='http", "src=\"//", "href=\"//", "url(http"})
    EXPECT_EQ(h.find(ref), std::string::npos) << ref;
  EXPECT_EQ(h.find("<script src"), std::string::npos);
  EXPECT_EQ(h.find("import("), std::string::npos);
  // The data script holds no "</" that would end it early.
  const std::size_t a = h.find("id=\"view3d-data\">"), b = h.find("</script>", a);
  ASSERT_NE(b, std::string::npos);
  EXPECT_EQ(h.substr(a, b - a).find("</"), std::string::npos);
}

// Issue 25's budget: a 355-umbrella design (hemisphere, `design --cells 14`: 4146 segments of 11
// centreline vertices, so 6 shown points each, plus 2 plate centres per umbrella) with a full
// run's analysis (20 path samples, 10 modes) and a 1800-vertex target. The size depends on these
// counts only (fixed-size arrays in base64), not on the coordinates.
TEST(View3d, A355UmbrellaDesignsViewStaysFarBelow15MB) {
  const int umbrellas = 355, segments = 4146, points = segments * 6 + 2 * umbrellas;
  View3dScene s;
  s.points = points;
  s.beam_sizes.assign(segments, 6);
  s.beam_umbrella.assign(segments, 0);
  s.beam_is_plate.assign(segments, false);
  std::vector<float> xyz(3 * points);
  for (std::size_t i = 0; i < xyz.size(); ++i) xyz[i] = static_cast<float>(std::fmod(i * 7.31, 2500.0));
  s.deployed.xyz = s.rest.xyz = xyz;
  s.path.assign(20, s.deployed);
  s.modes.assign(10, {"mode", std::vector<float>(xyz.size(), 0.25f)});
  s.point_deviation_mm.assign(points, 1.0f);
  s.deviation_max_mm = 10;
  for (int u = 0; u < umbrellas; ++u) {
    for (bool top : {true, false}) {
      View3dScene::Plate p;
      p.id = "U123/plate-bottom";
      p.umbrella = u;
      p.top = top;
      p.centre = segments * 6 + 2 * u + (top ? 0 : 1);
      p.triangles = {{p.centre, 0, 1}, {p.centre, 1, 2}, {p.centre, 2, 0}};
      p.deviation_mm = 1.234567;
      p.compressive_n = -2.345678;
      s.plates.push_back(p);
    }
    s.umbrellas.push_back({"U123", 45.678, 43.21, 2 * u, 2 * u + 1});
  }
  for (int v = 0; v < 1800; ++v) s.target.vertices.push_back({v * 1.0, v * 2.0, 3.0});
  for (int f = 0; f + 2 < 1800; ++f) s.target.faces.push_back({f, f + 1, f + 2});
  const std::size_t bytes = view3d_html(s).size();
  std::printf("3D view of a 355-umbrella design: %.2f MB (three.js included)\n", bytes / 1e6);
  EXPECT_LT(bytes, 9'000'000u);
}

TEST(View3d, AnInconsistentSceneIsRefused) {
  EXPECT_NO_THROW(small_scene().validate());
  View3dScene s = small_scene();
  s.deployed.xyz.pop_back();
  EXPECT_THROW(view3d_html(s), InvalidInput);
  s = small_scene();
  s.path[1].xyz[4] = std::nanf("");
  EXPECT_THROW(view3d_html(s), InvalidInput);
  s = small_scene();
  s.plates[0].triangles[0][1] = 7;  // no such point
  EXPECT_THROW(view3d_html(s), InvalidInput);
  s = small_scene();
  s.beam_sizes = {3, 5};  // more points than there are
  EXPECT_THROW(view3d_html(s), InvalidInput);
  s = small_scene();
  s.point_deviation_mm.resize(6);
  EXPECT_THROW(view3d_html(s), InvalidInput);
}

TEST(HtmlReport, ChartsRefuseNonFiniteValues) {
  EXPECT_NO_THROW(bar_chart_svg({1, -2, 3}, "t", "N", 0));
  EXPECT_NE(bar_chart_svg({1, -2, 3}, "t", "N", 0).find("#d62728"), std::string::npos);  // the negative bar
  EXPECT_THROW(bar_chart_svg({1, std::nan(""), 3}, "t", "N", 0), InvalidInput);
  EXPECT_THROW(bar_chart_svg({}, "t", "N", 0), InvalidInput);
}

}  // namespace
}  // namespace umbrella::io
