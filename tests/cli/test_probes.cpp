// Scene probes (shared/scene-format.md, `probes` and probes.csv): the reader
// refuses each bad probe naming its key; a run writes one row per output
// frame, the first at t = 0, with the columns in the scene's order. Truth:
// the lattice a block is filled on (its top particle), and fluid at rest.
#include "scene_test_util.h"

#include <flotsam/cli/scene.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#ifndef FLOTSAM_EXE
#error "FLOTSAM_EXE must name the flotsam binary"
#endif

namespace flotsam::cli {
namespace {

using namespace scene_test;
namespace fs = std::filesystem;

// A 0.4 × 0.28 × 0.3 m block (7 layers at r = 20 mm: the top particle at
// 0.26 m) in a tank, with `probes` spliced in.
std::string tankWithProbes(const std::string& probes) {
  return R"({ "name": "probes", "simulation": { "particle_radius": 0.02, "duration": 0.2, "output_fps": 10 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.4, 0.3, 0.3] } ] },
    "container": { "min": [0, 0, 0], "max": [0.4, 0.6, 0.3] },
    "probes": [ )" +
         probes + " ] }";
}

TEST(Probes, AreRefusedWithTheirKeyNamed) {
  const auto e = errorsOf(tankWithProbes(R"(
      { "name": "A", "kind": "depth", "at": [0, 0, 0] },
      { "name": "A", "kind": "height", "at": [0, 0, 0] },
      { "name": "B,C", "kind": "height", "at": [0, 0, 0] },
      { "name": "D", "kind": "pressure" },
      { "name": "V", "kind": "velocity", "at": [0, 0, 0] },
      { "name": "V_y", "kind": "height", "at": [0, 0, 0] },
      { "name": "E", "kind": "height", "at": [0, 0, 0], "radius": 1 },
      3)"));
  EXPECT_ERROR(e,
               "probes[0].kind: expected \"height\", \"pressure\" or \"velocity\", got \"depth\"");
  EXPECT_ERROR(e, "probes[1].name: duplicate name \"A\" (also probes[0].name)");
  EXPECT_ERROR(e, "probes[2].name: must not hold commas");
  EXPECT_ERROR(e, "probes[3]", "at");
  EXPECT_ERROR(e, "probes[5].name: \"V_y\" is also a column of the velocity probe \"V\"");
  EXPECT_ERROR(e, "probes[6]", "radius");
  EXPECT_ERROR(e, "probes[7]: expected an object");
  EXPECT_TRUE(
      parse(tankWithProbes(R"({ "name": "H", "kind": "height", "at": [0.2, 0, 0.15] })")).ok());
}

std::vector<std::vector<std::string>> readCsv(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

TEST(Probes, WriteOneRowPerFrameFromTheFirstAtTimeZero) {
  const fs::path dir = tempDir("probes_run");
  std::ofstream(dir / "p.json") << tankWithProbes(R"(
      { "name": "H", "kind": "height", "at": [0.2, 0.1, 0.15] },
      { "name": "P", "kind": "pressure", "at": [0.2, 0, 0.15] },
      { "name": "V", "kind": "velocity", "at": [0.2, 0.1, 0.15] },
      { "name": "dry", "kind": "height", "at": [5, 0, 5] },
      { "name": "air", "kind": "pressure", "at": [0.2, 0.5, 0.15] })");
  const std::string command = std::string(FLOTSAM_EXE) + " run " + (dir / "p.json").string() +
                              " --out " + (dir / "o").string() + " --quiet";
  ASSERT_EQ(std::system(command.c_str()), 0);
  const auto probes = readCsv(dir / "o" / "probes.csv");
  const auto fluid = readCsv(dir / "o" / "fluid.csv");
  ASSERT_EQ(probes.size(), 4u);  // the header and t = 0, 0.1, 0.2
  ASSERT_EQ(probes.size(), fluid.size());
  EXPECT_EQ(probes[0],
            (std::vector<std::string>{"time", "H", "P", "V_x", "V_y", "V_z", "dry", "air"}));
  for (std::size_t k = 1; k < probes.size(); ++k) {
    ASSERT_EQ(probes[k].size(), 8u);
    EXPECT_EQ(probes[k][0], fluid[k][0]) << "row " << k;
  }
  // At t = 0: the top particle (0.26 m) + r above the probe at 0.1 m; the
  // block at rest; no water near the dry probes.
  EXPECT_NEAR(std::stod(probes[1][1]), 0.26 + 0.02 - 0.1, 1e-6);
  for (int c = 3; c <= 5; ++c) EXPECT_EQ(std::stod(probes[1][c]), 0) << probes[0][c];
  EXPECT_EQ(std::stod(probes[1][6]), 0);
  EXPECT_EQ(std::stod(probes[1][7]), 0);
  // Later, the pressure on the floor is the column's weight's order of magnitude.
  EXPECT_GT(std::stod(probes[3][2]), 0.5 * 1000 * 9.81 * 0.28);
  EXPECT_LT(std::stod(probes[3][2]), 1.5 * 1000 * 9.81 * 0.28);
  fs::remove_all(dir);
}

// Truth: the time mean of still water's pressure does not depend on how
// often it is read. A 0.1 m column settling in a 0.1 × 0.05 m tank at
// r = 5 mm, a pressure probe on the floor, read at 100 and at 30 frames a
// second: its mean over the rows of the last 0.5 s of 1 s must agree
// within 2% (the probe's hydrostatic target). A single step's pressure
// swings from step to step, and the last steps before a frame are cut to
// land on it: a probe that read the frame's last step read 970 and 1019 Pa
// here (1.49 and 1.13 of ρ0 g H at r = 2.5 mm). It reads the pressure
// averaged over the frame's steps (0.915 and 0.913 of ρ0 g H there).
TEST(Probes, ReadTheSameMeanPressureInStillWaterAtAnyFrameRate) {
  constexpr double kSameTol = 0.02;
  const fs::path dir = tempDir("probes_rate");
  std::ofstream(dir / "still.json") << R"({ "name": "still",
    "simulation": { "particle_radius": 0.005, "duration": 1.0, "output_fps": 100 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.1, 0.1, 0.05] } ] },
    "container": { "min": [0, 0, 0], "max": [0.1, 0.15, 0.05], "open_top": true },
    "probes": [ { "name": "floor", "kind": "pressure", "at": [0.05, 0, 0.025] } ] })";
  double mean[2] = {0, 0};
  const char* rates[2] = {"100", "30"};
  for (int k = 0; k < 2; ++k) {
    const fs::path out = dir / rates[k];
    std::string command = FLOTSAM_EXE;
    command += " run " + (dir / "still.json").string() + " --out " + out.string();
    command += " --quiet --set simulation.output_fps=";
    command += rates[k];
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    const auto rows = readCsv(out / "probes.csv");
    int count = 0;
    for (std::size_t r = 1; r < rows.size(); ++r)
      if (std::stod(rows[r][0]) >= 0.5 - 1e-9) {
        mean[k] += std::stod(rows[r][1]);
        ++count;
      }
    ASSERT_GT(count, 10);
    mean[k] /= count;
  }
  std::printf("[ measured ] floor probe's mean %.1f Pa at 100 frames/s, %.1f Pa at 30 (%+.2f%%)\n",
              mean[0], mean[1], 100 * (mean[1] - mean[0]) / mean[0]);
  EXPECT_NEAR(mean[1] / mean[0], 1, kSameTol);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace flotsam::cli
