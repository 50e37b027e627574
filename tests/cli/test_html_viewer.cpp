// `flotsam run --html` (shared/scene-format.md; cli/include/flotsam/cli/
// html_viewer.h): what the recorder keeps of each frame and within its cap,
// the page's escaping, and the program's view.html after a run that
// finished, diverged or was interrupted, and without three.js.
#include "output/html_viewer.h"

#include "run_child.h"

#include <gtest/gtest.h>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#ifndef FLOTSAM_EXE
#error "FLOTSAM_EXE must name the flotsam binary"
#endif

namespace {

namespace fs = std::filesystem;
using flotsam::Real;
using flotsam::Vec3;
using namespace flotsam::cli;
using flotsam::test::Child;
using flotsam::test::ChildOutcome;
using flotsam::test::readText;

// The scenes here end within a second; a run past this is hung.
constexpr auto kRunTimeout = std::chrono::seconds(60);
// uint16 coordinates within a frame's bounds: half a step of extent/65535,
// plus float rounding of the decoded value (a few ulps of a 1 m coordinate).
constexpr double kHalfStep = 0.5 / 65535;
constexpr double kFloatSlack = 1e-6;

// A 0.4 m pool with a box body, as in the fault tests.
constexpr const char* kPoolScene = R"({
  "name": "pool",
  "simulation": { "particle_radius": 0.025, "solver": "dfsph", "duration": 0.2, "output_fps": 25 },
  "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.4, 0.2, 0.2] } ] },
  "container": { "min": [0, 0, 0], "max": [0.4, 0.4, 0.2], "open_top": true },
  "bodies": [
    { "name": "brick", "shape": { "type": "box", "half_extents": [0.06, 0.05, 0.05] }, "density": 500,
      "position": [0.2, 0.3, 0.1], "rotation": { "axis": [0, 0, 1], "angle_deg": 10 } }
  ]
})";

std::uint16_t u16(const std::vector<std::uint8_t>& d, std::size_t at) {
  return std::uint16_t(d[at] | (d[at + 1] << 8));
}

// Deterministic points in [lo, lo + extent), a linear congruential sequence.
std::vector<Vec3> points(std::size_t n, const Vec3& lo, const Vec3& extent) {
  std::vector<Vec3> p(n);
  std::uint64_t s = 12345;
  const auto next = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return double(s >> 11) / double(1ull << 53);
  };
  for (Vec3& x : p)
    for (int k = 0; k < 3; ++k) x[k] = lo[k] + Real(next()) * extent[k];
  return p;
}

ViewerSettings settings(std::size_t cap = kViewerMaxFrameBytes) {
  ViewerSettings s;
  s.name = "test";
  s.particleRadius = 0.01;
  s.duration = 1;
  s.outputFps = 50;
  s.speedScale = 2;
  s.pressureScale = 1000;
  s.maxFrameBytes = cap;
  return s;
}

TEST(ViewerRecorder, QuantizesPositionsWithinHalfAStepOfTheFramesBounds) {
  const Vec3 lo(-0.3f, 0.1f, 0.2f), extent(1.6f, 0.8f, 0.4f);
  const std::vector<Vec3> x = points(500, lo, extent);
  std::vector<Vec3> v(x.size());
  std::vector<Real> p(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    v[i] = Vec3(Real(i) * 0.01f, 0, 0);  // 0 to 4.99 m/s, past the fixed 2 m/s scale
    p[i] = Real(i) * 4 - 500;            // negative pressures draw as 0
  }
  ViewerRecorder r(settings());
  r.addFrame(0, 0.0, x, v, p, {});
  const auto frames = r.frames();
  ASSERT_EQ(frames.size(), 1u);
  const ViewerFrame& f = *frames[0];
  ASSERT_EQ(f.particles, x.size());
  ASSERT_EQ(f.data.size(), x.size() * kViewerBytesPerParticle);
  // Speeds are coded as fractions of the frame's own top speed.
  EXPECT_EQ(f.topSpeed, float(v.back().norm()));
  for (std::size_t i = 0; i < x.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const double flo = f.lo[std::size_t(k)], fhi = f.hi[std::size_t(k)];
      EXPECT_LE(flo, x[i][k]);
      EXPECT_GE(fhi, x[i][k]);
      const double decoded = flo + (fhi - flo) * u16(f.data, 6 * i + 2 * std::size_t(k)) / 65535.0;
      EXPECT_NEAR(decoded, double(x[i][k]), kHalfStep * (fhi - flo) + kFloatSlack) << i << " " << k;
    }
    const double speed = double(v[i].norm()) / double(f.topSpeed);
    EXPECT_NEAR(f.data[6 * x.size() + i] / 255.0, speed, 0.5 / 255) << i;
    const double pressure = std::clamp(double(p[i]) / 1000, 0.0, 1.0);
    EXPECT_NEAR(f.data[7 * x.size() + i] / 255.0, pressure, 0.5 / 255) << i;
  }
}

TEST(ViewerRecorder, KeepsEveryStrideThFrameAndTheLastWithinItsCap) {
  const std::vector<Vec3> x = points(100, Vec3::Zero(), Vec3::Ones());
  const std::size_t frameBytes = x.size() * kViewerBytesPerParticle;
  constexpr std::size_t kCapFrames = 10;
  for (const std::uint64_t count : {1u, 5u, 10u, 11u, 37u, 64u, 65u, 300u}) {
    ViewerRecorder r(settings(kCapFrames * frameBytes));
    for (std::uint64_t k = 0; k < count; ++k) {
      r.addFrame(k, double(k) / 50, x, {}, {}, {});
      // Bounded: the cap, plus the latest frame held outside it.
      ASSERT_LE(r.heldBytes(), (kCapFrames + 1) * frameBytes) << count << " frame " << k;
    }
    const auto frames = r.frames();
    const std::uint64_t stride = r.stride();
    ASSERT_FALSE(frames.empty());
    EXPECT_EQ(frames.front()->index, 0u);
    EXPECT_EQ(frames.back()->index, count - 1) << "the last frame is always kept";
    for (std::size_t i = 1; i + 1 < frames.size(); ++i)
      EXPECT_EQ(frames[i]->index, frames[i - 1]->index + stride) << count;
    // Not thinned more than the cap needs: half the stride would not fit.
    const std::uint64_t multiples = (count - 1) / stride + 1;
    EXPECT_LE(multiples, kCapFrames) << count;
    if (stride > 1) {
      EXPECT_GT((count - 1) / (stride / 2) + 1, kCapFrames) << count;
    }
    EXPECT_EQ(r.recorded(), count);
  }
}

TEST(Base64, EncodesTheVectorsOfRfc4648) {
  const std::pair<const char*, const char*> vectors[] = {{"", ""},
                                                         {"f", "Zg=="},
                                                         {"fo", "Zm8="},
                                                         {"foo", "Zm9v"},
                                                         {"foob", "Zm9vYg=="},
                                                         {"fooba", "Zm9vYmE="},
                                                         {"foobar", "Zm9vYmFy"}};
  for (const auto& [in, expected] : vectors) {
    std::string out;
    const std::string s(in);
    appendBase64({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}, out);
    EXPECT_EQ(out, expected) << in;
  }
}

class HtmlRun : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    m_dir = fs::temp_directory_path() /
            (std::string("flotsam_test_html_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
    std::ofstream(m_dir / "pool.json") << kPoolScene;
  }
  void TearDown() override { fs::remove_all(m_dir); }

  ChildOutcome run(const std::vector<std::string>& args,
                   const std::map<std::string, std::string>& env = {}) const {
    Child child(FLOTSAM_EXE, args, m_dir, env);
    return child.wait(kRunTimeout);
  }

  fs::path m_dir;
};

// The FRAMES entries of a page's text, one a line.
std::vector<nlohmann::json> pageFrames(const std::string& page) {
  std::vector<nlohmann::json> frames;
  std::stringstream ss(page);
  for (std::string line; std::getline(ss, line);) {
    if (line.rfind("{\"k\":", 0) != 0) continue;
    if (!line.empty() && line.back() == ',') line.pop_back();
    frames.push_back(nlohmann::json::parse(line, nullptr, false));
  }
  return frames;
}
std::vector<nlohmann::json> pageFrames(const fs::path& page) { return pageFrames(readText(page)); }

// The page holds one frame per fluid.csv row, at its time, with its particle count.
void expectFramesOfTheRows(const fs::path& dir) {
  const std::vector<nlohmann::json> frames = pageFrames(dir / "view.html");
  std::vector<std::vector<std::string>> rows;
  std::stringstream ss(readText(dir / "fluid.csv"));
  std::string line;
  std::getline(ss, line);
  while (std::getline(ss, line)) {
    std::vector<std::string> cells;
    std::stringstream cs(line);
    for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  ASSERT_FALSE(rows.empty());
  ASSERT_EQ(frames.size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    ASSERT_FALSE(frames[k].is_discarded()) << k;
    EXPECT_EQ(frames[k]["k"].get<std::uint64_t>(), k);
    EXPECT_DOUBLE_EQ(frames[k]["t"].get<double>(), std::stod(rows[k][0])) << k;
    EXPECT_EQ(frames[k]["n"].get<std::uint64_t>(), std::stoull(rows[k][3])) << k;
    EXPECT_EQ(frames[k]["b"].size(), 1u) << "one pose per body";
  }
}

// META of a written page: the object after "const META = ", to its line's end.
nlohmann::json pageMeta(const std::string& page) {
  const std::string tag = "const META = ";
  const std::size_t at = page.find(tag);
  if (at == std::string::npos) return nlohmann::json();
  const std::size_t end = page.find(";\n", at);
  return nlohmann::json::parse(page.substr(at + tag.size(), end - at - tag.size()), nullptr, false);
}

// Writes the page of `r` into a fresh folder and returns its text.
std::string pageOf(const ViewerRecorder& r, const std::string& tag) {
  const fs::path dir =
      fs::temp_directory_path() / ("flotsam_test_page_" + tag + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const flotsam::Result<void> written = r.write(dir / "view.html", "var THREE = {};");
  EXPECT_TRUE(written) << written.error();
  const std::string page = readText(dir / "view.html");
  fs::remove_all(dir);
  return page;
}

TEST(ViewerRecorder, ScalesSpeedsToTheRunsTopSpeedNotAFixedOne) {
  ViewerRecorder r(settings());  // a fixed scale of 2 m/s
  const std::vector<Vec3> x = points(50, Vec3::Zero(), Vec3::Ones());
  // Frame 0: speeds 0.02 k (up to 0.98 m/s); frame 1: up to 3.5 m/s.
  std::vector<Vec3> slow(x.size()), fast(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    slow[k] = Vec3(Real(0.02 * double(k)), 0, 0);
    fast[k] = Vec3(0, Real(-3.5 * double(k) / double(x.size() - 1)), 0);
  }
  r.addFrame(0, 0, x, slow, {}, {});
  r.addFrame(1, 0.02, x, fast, {}, {});
  const std::string page = pageOf(r, "speed");
  const nlohmann::json meta = pageMeta(page);
  ASSERT_TRUE(meta.is_object());
  // The legend's top is the run's top speed.
  EXPECT_DOUBLE_EQ(meta["speed_scale"].get<double>(), 3.5);
  // Each particle's drawn fraction, code / 255 × the frame's top speed over
  // the page's, is its speed over 3.5 m/s within half a code of the frame.
  const std::vector<nlohmann::json> frames = pageFrames(page);
  ASSERT_EQ(frames.size(), 2u);
  const auto shown = r.frames();
  for (std::size_t f = 0; f < 2; ++f) {
    const std::vector<Vec3>& v = f == 0 ? slow : fast;
    const double top = frames[f].value("vs", 0.0);
    ASSERT_GT(top, 0) << f;
    for (std::size_t k = 0; k < x.size(); ++k) {
      const double drawn = shown[f]->data[6 * x.size() + k] / 255.0 * top / 3.5;
      EXPECT_NEAR(drawn, double(v[k].norm()) / 3.5, 0.5 / 255 * top / 3.5 + 1e-6) << f << " " << k;
    }
  }
}

TEST(ViewerRecorder, KeepsTheFixedSpeedScaleWhenNothingMoves) {
  ViewerRecorder r(settings());
  const std::vector<Vec3> x = points(10, Vec3::Zero(), Vec3::Ones());
  r.addFrame(0, 0, x, std::vector<Vec3>(x.size(), Vec3::Zero()), {}, {});
  EXPECT_DOUBLE_EQ(pageMeta(pageOf(r, "still"))["speed_scale"].get<double>(), 2.0);
}

TEST(ViewerRecorder, RecordsEachFramesTopPressureForThePageToOpenAt) {
  ViewerRecorder r(settings());
  const std::vector<Vec3> x = points(10, Vec3::Zero(), Vec3::Ones());
  r.addFrame(0, 0, x, {}, std::vector<Real>(x.size(), 0), {});
  std::vector<Real> p(x.size(), Real(120));
  p[3] = Real(640);
  r.addFrame(1, 0.02, x, {}, p, {});
  const std::vector<nlohmann::json> frames = pageFrames(pageOf(r, "pressure"));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].value("pm", -1.0), 0.0);
  EXPECT_EQ(frames[1].value("pm", -1.0), 640.0);
}

TEST(ViewerRecorder, SaysWhichFramesItKeepsAsAnOrdinal) {
  const std::vector<Vec3> x = points(100, Vec3::Zero(), Vec3::Ones());
  const std::size_t frameBytes = x.size() * kViewerBytesPerParticle;
  // A cap of 10 frames: 11 frames give every second, 37 every 4th.
  for (const auto& [count, words] :
       {std::pair{11u, "every second frame"}, std::pair{37u, "every 4th frame"}}) {
    ViewerRecorder r(settings(10 * frameBytes));
    for (std::uint64_t k = 0; k < count; ++k) r.addFrame(k, double(k) / 50, x, {}, {}, {});
    const std::string note = pageMeta(pageOf(r, "note"))["note"].get<std::string>();
    EXPECT_NE(note.find(words), std::string::npos) << note;
    EXPECT_EQ(note.find("-th"), std::string::npos) << note;
  }
}

TEST_F(HtmlRun, WritesAFrameOfThePagePerRowOfFluidCsv) {
  const ChildOutcome o = run({"run", "pool.json", "--out", "o", "--quiet", "--html"});
  ASSERT_EQ(o.code, 0) << o.err;
  expectFramesOfTheRows(m_dir / "o");
  const std::string page = readText(m_dir / "o" / "view.html");
  EXPECT_NE(page.find("\"name\":\"pool\""), std::string::npos);
  EXPECT_NE(page.find("\"type\":\"box\""), std::string::npos);
  EXPECT_FALSE(fs::exists(m_dir / "o" / "view.html.tmp"));
}

TEST_F(HtmlRun, RefusesAMissingThreeJsWithExitTwoBeforeWritingAnything) {
  const ChildOutcome o = run({"run", "pool.json", "--out", "o", "--quiet", "--html"},
                             {{"FLOTSAM_THREE_JS", "/nonexistent/three.min.js"}});
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_EQ(o.err,
            "error: pool.json: --html: three.js /nonexistent/three.min.js: not found: install the "
            "Debian package libjs-three\n");
  EXPECT_FALSE(fs::exists(m_dir / "o")) << "nothing is written";
}

TEST_F(HtmlRun, WritesThePageOfARunThatDiverged) {
  // The fault tests' thrown body: 1 kg/m³ under water, coupled weakly with
  // no least inertia, is thrown faster than the scene allows within a few
  // frames.
  const ChildOutcome o =
      run({"run", "pool.json", "--out", "o", "--quiet", "--html", "--set", "simulation.duration=1",
           "--set", "bodies.0.density=1", "--set", "bodies.0.position=[0.2,0.15,0.1]", "--set",
           "simulation.coupling=weak", "--set", "simulation.added_mass=0"});
  ASSERT_EQ(o.code, 3) << o.err;
  expectFramesOfTheRows(m_dir / "o");
}

TEST_F(HtmlRun, WritesThePageOfAnInterruptedRun) {
  for (const int sig : {SIGINT, SIGTERM}) {
    const fs::path out = m_dir / ("o" + std::to_string(sig));
    Child child(FLOTSAM_EXE,
                {"run", "pool.json", "--out", out.string(), "--quiet", "--html", "--set",
                 "simulation.duration=60"},
                m_dir);
    // Three rows written: the run is under way.
    const auto deadline = std::chrono::steady_clock::now() + kRunTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string text = readText(out / "fluid.csv");
      if (std::count(text.begin(), text.end(), '\n') >= 4) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    child.signal(sig);
    const ChildOutcome o = child.wait(kRunTimeout);
    ASSERT_EQ(o.code, 128 + sig) << o.err;
    expectFramesOfTheRows(out);
  }
}

// The page's META object.
nlohmann::json pageMeta(const fs::path& page) {
  std::stringstream ss(readText(page));
  constexpr std::string_view kPrefix = "const META = ";
  for (std::string line; std::getline(ss, line);) {
    if (line.rfind(kPrefix, 0) != 0) continue;
    line = line.substr(kPrefix.size());
    if (!line.empty() && line.back() == ';') line.pop_back();
    return nlohmann::json::parse(line, nullptr, false);
  }
  return nlohmann::json();
}

std::vector<float> floatsOfBase64(const std::string& text) {
  std::vector<std::uint8_t> bytes;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : text) {
    const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char* at = std::strchr(alphabet, c);
    if (c == '=' || !at) break;
    acc = acc << 6 | std::uint32_t(at - alphabet);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bytes.push_back(std::uint8_t(acc >> bits));
    }
  }
  std::vector<float> out(bytes.size() / sizeof(float));
  std::memcpy(out.data(), bytes.data(), out.size() * sizeof(float));
  return out;
}

TEST_F(HtmlRun, DrawsMeshAndConvexBodiesAsTheirTrianglesInTheBodyFrame) {
  // A 0.12 x 0.1 x 0.08 m box as an OBJ with its origin at a corner; in the
  // body frame (centre of mass, principal axes) it is centred on the origin.
  constexpr double kA = 0.12, kB = 0.1, kC = 0.08;
  // Float corners of a 0.1 m box: sums of a dozen triangles to 1e-6.
  constexpr double kFloatTolerance = 1e-6;
  std::ofstream(m_dir / "box.obj") << "v 0 0 0\nv 0.12 0 0\nv 0.12 0.1 0\nv 0 0.1 0\n"
                                      "v 0 0 0.08\nv 0.12 0 0.08\nv 0.12 0.1 0.08\nv 0 0.1 0.08\n"
                                      "f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
                                      "f 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n";
  for (const std::string type : {"mesh", "convex"}) {
    const std::string out = "o_" + type;
    const ChildOutcome o = run({"run", "pool.json", "--out", out, "--quiet", "--html", "--set",
                                "simulation.duration=0.04", "--set",
                                "bodies.0.shape={\"type\":\"" + type + "\",\"file\":\"box.obj\"}",
                                "--set", "bodies.0.position=[0.14,0.25,0.06]"});
    ASSERT_EQ(o.code, 0) << o.err;
    const nlohmann::json meta = pageMeta(m_dir / out / "view.html");
    ASSERT_TRUE(meta.is_object()) << type;
    ASSERT_EQ(meta["bodies"].size(), 1u);
    const nlohmann::json& body = meta["bodies"][0];
    ASSERT_EQ(body["type"], "mesh") << type;
    const std::vector<float> t = floatsOfBase64(body["triangles"].get<std::string>());
    ASSERT_EQ(t.size() % 9, 0u);
    ASSERT_GE(t.size() / 9, 12u) << type;
    double area = 0, volume = 0;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    for (std::size_t i = 0; i < t.size(); i += 9) {
      const Eigen::Vector3d a(t[i], t[i + 1], t[i + 2]), b(t[i + 3], t[i + 4], t[i + 5]),
          c(t[i + 6], t[i + 7], t[i + 8]);
      area += 0.5 * (b - a).cross(c - a).norm();
      volume += a.dot(b.cross(c)) / 6;  // the divergence theorem, over a closed surface
      for (const auto* p : {&a, &b, &c}) lo = lo.cwiseMin(*p), hi = hi.cwiseMax(*p);
    }
    EXPECT_NEAR(area, 2 * (kA * kB + kB * kC + kC * kA), kFloatTolerance) << type;
    EXPECT_NEAR(std::abs(volume), kA * kB * kC, kFloatTolerance) << type;
    // The principal axes of a box are its edges, up to their order and sign.
    std::array<double, 3> extent{hi.x() - lo.x(), hi.y() - lo.y(), hi.z() - lo.z()};
    std::sort(extent.begin(), extent.end());
    EXPECT_NEAR(extent[0], kC, kFloatTolerance) << type;
    EXPECT_NEAR(extent[1], kB, kFloatTolerance) << type;
    EXPECT_NEAR(extent[2], kA, kFloatTolerance) << type;
    EXPECT_NEAR((lo + hi).norm(), 0, kFloatTolerance)
        << type << ": not centred on the centre of mass";
  }
}

TEST(ViewerPage, KeepsEveryScriptElementWholeWhateverTheNameAndThreeJsHold) {
  const fs::path dir =
      fs::temp_directory_path() / ("flotsam_test_page_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  ViewerSettings s = settings();
  s.name = "</script><script>alert(1)</script>";
  ViewerRecorder r(s);
  const std::vector<Vec3> x = points(10, Vec3::Zero(), Vec3::Ones());
  r.addFrame(0, 0, x, {}, {}, {});
  const flotsam::Result<void> written =
      r.write(dir / "view.html", "var THREE = {}; var s = '</script>';");
  ASSERT_TRUE(written) << written.error();
  const std::string page = readText(dir / "view.html");
  fs::remove_all(dir);
  // Four elements: three.js, the data, the player; each closes once.
  std::size_t opened = 0, closed = 0;
  for (std::size_t at = page.find("<script>"); at != std::string::npos;
       at = page.find("<script>", at + 1))
    ++opened;
  for (std::size_t at = page.find("</script>"); at != std::string::npos;
       at = page.find("</script>", at + 1))
    ++closed;
  EXPECT_EQ(opened, 3u);
  EXPECT_EQ(closed, 3u);
}

}  // namespace
