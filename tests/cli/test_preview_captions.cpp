// The preview frames' captions (preview_renderer.h): the simulated time,
// the scene's name and the colour legend are drawn where the renderer says,
// the time's pixels change with the time and nothing else does, the
// legend's colours run monotonically from slow to fast, and a run's PNG
// frames carry them.
#include "output/preview_renderer.h"

#include "png_decode.h"
#include "run_child.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#ifndef FLOTSAM_EXE
#error "FLOTSAM_EXE must name the flotsam binary"
#endif

namespace {

namespace fs = std::filesystem;
using flotsam::Aabb;
using flotsam::Real;
using flotsam::Vec3;
using flotsam::cli::PixelRect;
using flotsam::cli::PreviewRenderer;

constexpr int kWidth = 640, kHeight = 480;  // the run's preview size
// The legend's rows are the colour map at evenly spaced speeds, rounded to
// bytes: a hue may step back by the rounding of one channel (under 1°).
constexpr double kHueRoundingDeg = 1.0;
// The colour map runs from deep blue (hue 221°) to red (hue 3°).
constexpr double kMinSlowHueDeg = 200, kMaxFastHueDeg = 20;

PreviewRenderer renderer() {
  return PreviewRenderer(Aabb{Vec3::Zero(), Vec3(1, 0.5f, 0.5f)}, Real(0.01), Real(2), kWidth,
                         kHeight);
}

bool inside(const PixelRect& r, int x, int y) {
  return x >= r.x && y >= r.y && x < r.x + r.width && y < r.y + r.height;
}

// Pixels of `rect` in which images a and b (3 bytes a pixel, kWidth wide) differ.
std::size_t differing(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b,
                      const PixelRect& rect, bool outside = false) {
  std::size_t n = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      if (inside(rect, x, y) == outside) continue;
      const std::size_t at = 3 * (std::size_t(y) * kWidth + std::size_t(x));
      if (a[at] != b[at] || a[at + 1] != b[at + 1] || a[at + 2] != b[at + 2]) ++n;
    }
  return n;
}

// Pixels of `rect` brighter than any colour the renderer draws but text (all channels > 200).
std::size_t textPixels(const std::vector<std::uint8_t>& rgb, const PixelRect& rect) {
  std::size_t n = 0;
  for (int y = rect.y; y < rect.y + rect.height; ++y)
    for (int x = rect.x; x < rect.x + rect.width; ++x) {
      const std::size_t at = 3 * (std::size_t(y) * kWidth + std::size_t(x));
      if (rgb[at] > 200 && rgb[at + 1] > 200 && rgb[at + 2] > 200) ++n;
    }
  return n;
}

double hueDeg(double r, double g, double b) {
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b}), d = mx - mn;
  if (d <= 0) return 0;
  double h = mx == r ? std::fmod((g - b) / d, 6.0) : mx == g ? (b - r) / d + 2 : (r - g) / d + 4;
  h *= 60;
  return h < 0 ? h + 360 : h;
}

TEST(PreviewCaptions, DrawsTheTimeInItsPlaceAndChangesNothingElseWithIt) {
  PreviewRenderer a = renderer(), b = renderer(), c = renderer();
  a.drawCaptions("dam_break", 0.1);
  b.drawCaptions("dam_break", 0.35);
  c.drawCaptions("dam_break", 0.1);
  const PixelRect time = a.timeRect();
  ASSERT_GT(time.width, 0);
  EXPECT_GT(textPixels(a.rgb(), time), 0u);
  EXPECT_GT(differing(a.rgb(), b.rgb(), time), 0u) << "0.1 s and 0.35 s look the same";
  EXPECT_EQ(differing(a.rgb(), b.rgb(), time, /*outside=*/true), 0u);
  EXPECT_EQ(differing(a.rgb(), c.rgb(), time), 0u) << "the same time drawn twice differs";
}

TEST(PreviewCaptions, DrawsTheNameInItsPlace) {
  PreviewRenderer a = renderer(), b = renderer(), blank = renderer();
  a.drawCaptions("dam_break", 0.1);
  b.drawCaptions("buoyancy", 0.1);
  blank.drawCaptions("", 0.1);
  const PixelRect name = a.nameRect();
  EXPECT_GT(textPixels(a.rgb(), name), 0u);
  EXPECT_EQ(textPixels(blank.rgb(), name), 0u);
  EXPECT_GT(differing(a.rgb(), b.rgb(), name), 0u);
  EXPECT_EQ(differing(a.rgb(), b.rgb(), name, /*outside=*/true), 0u);
  // A name longer than the line is cut inside its rectangle.
  PreviewRenderer longName = renderer();
  longName.drawCaptions(std::string(500, 'W'), 0.1);
  EXPECT_EQ(differing(longName.rgb(), blank.rgb(), name, /*outside=*/true), 0u);
}

TEST(PreviewCaptions, DrawsALegendWhoseHueFallsFromSlowBlueToFastRed) {
  PreviewRenderer r = renderer();
  r.drawCaptions("x", 0);
  const PixelRect bar = r.legendRect();
  ASSERT_GT(bar.height, 20);
  const std::vector<std::uint8_t>& rgb = r.rgb();
  const int x = bar.x + bar.width / 2;
  double previous = 361;
  std::vector<double> hues;
  for (int y = bar.y; y < bar.y + bar.height; ++y) hues.push_back(0);
  // Bottom (slow) to top (fast).
  for (int y = bar.y + bar.height - 1; y >= bar.y; --y) {
    const std::size_t at = 3 * (std::size_t(y) * kWidth + std::size_t(x));
    const double h = hueDeg(rgb[at], rgb[at + 1], rgb[at + 2]);
    EXPECT_LE(h, previous + kHueRoundingDeg) << "row " << y;
    previous = std::min(previous, h);
    if (y == bar.y + bar.height - 1) {
      EXPECT_GT(h, kMinSlowHueDeg) << "the slow end is not blue";
    }
    if (y == bar.y) {
      EXPECT_LT(h, kMaxFastHueDeg) << "the fast end is not red";
    }
  }
}

TEST(PreviewCaptions, ARunsPngFramesCarryTheTimeAndTheName) {
  const fs::path dir =
      fs::temp_directory_path() / ("flotsam_test_captions_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "tiny.json") << R"({
    "name": "tiny",
    "simulation": { "particle_radius": 0.025, "duration": 0.05, "output_fps": 40 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.1, 0.1, 0.1] } ] },
    "container": { "min": [0, 0, 0], "max": [0.2, 0.2, 0.1] }
  })";
  flotsam::test::Child run(FLOTSAM_EXE, {"run", "tiny.json", "--out", "o", "--quiet", "--png"},
                           dir);
  const auto o = run.wait(std::chrono::seconds(60));
  ASSERT_EQ(o.code, 0) << o.err;
  std::string e0, e2;
  const auto f0 = flotsam::test::decodePng(
      flotsam::test::readText(dir / "o" / "frames" / "frame_00000.png"), e0);
  const auto f2 = flotsam::test::decodePng(
      flotsam::test::readText(dir / "o" / "frames" / "frame_00002.png"), e2);
  fs::remove_all(dir);
  ASSERT_EQ(f0.width, kWidth) << e0;
  ASSERT_EQ(f2.width, kWidth) << e2;
  const PreviewRenderer r = renderer();
  EXPECT_GT(textPixels(f0.rgb, r.nameRect()), 0u);
  EXPECT_EQ(differing(f0.rgb, f2.rgb, r.nameRect()), 0u);
  EXPECT_GT(differing(f0.rgb, f2.rgb, r.timeRect()), 0u) << "t = 0 and t = 0.05 s look the same";
}

}  // namespace
