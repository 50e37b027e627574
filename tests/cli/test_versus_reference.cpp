// bench/versus_reference.sh against a stand-in for SPlisHSPlasH whose
// printed timings are known: the rows must carry exactly those figures, ours
// must come from our own run, the programs must alternate, and a missing
// reference must be refused with exit 2 and nothing written.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "run_child.h"

#ifndef FLOTSAM_EXE
#error "FLOTSAM_EXE must name the flotsam binary"
#endif
#ifndef FLOTSAM_VERSUS_SCRIPT
#error "FLOTSAM_VERSUS_SCRIPT must name bench/versus_reference.sh"
#endif

namespace {

namespace fs = std::filesystem;
using flotsam::test::Child;
using flotsam::test::ChildOutcome;
using flotsam::test::readText;

// Short runs of ours (0.01 s at r = 25 mm) and the stand-in: seconds.
constexpr std::chrono::seconds kTimeout{180};
// The CSV prints 6 significant digits: one printed value is good to 5e-6
// relative, a ratio of two to 1e-5.
constexpr double kPrinted = 1e-5;
constexpr double kPrintedRatio = 2e-5;

// What the stand-in prints, as SPlisHSPlasH's Timing and Counting do at exit.
constexpr double kRefParticles = 1000;
constexpr double kRefAvgMs = 2.5;
constexpr double kRefSumMs = 100;  // so 40 steps and a 0.1 s loop
constexpr double kRefDensityIterations = 3;
constexpr double kRefDivergenceIterations = 1.5;
constexpr double kRefSimulated = 0.2;

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("versus_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void writeFile(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// A stand-in reference: bin/SPHSimulator printing known timings, and a stock
// scene with the dam break's geometry (the fields the script reads).
fs::path writeStandIn(const fs::path& dir) {
  const fs::path ref = dir / "reference";
  std::ostringstream sh;
  sh << "#!/bin/sh\n"
     << "echo \"[info] Number of fluid particles: " << kRefParticles << "\"\n"
     << "echo \"[info] Average time: SimStep: " << kRefAvgMs << " ms\"\n"
     << "echo \"[info] Time sum: SimStep: " << kRefSumMs << " ms\"\n"
     << "echo \"[info] Average number: DFSPH - iterations: " << kRefDensityIterations << "\"\n"
     << "echo \"[info] Average number: DFSPH - iterationsV: " << kRefDivergenceIterations << "\"\n"
     << "echo \"[info] Total number: Time step size: " << kRefSimulated << "\"\n";
  writeFile(ref / "bin" / "SPHSimulator", sh.str());
  ::chmod((ref / "bin" / "SPHSimulator").c_str(), 0755);
  writeFile(ref / "data" / "Scenes" / "DamBreakModel.json", R"({
  "Configuration": { "particleRadius": 0.025, "simulationMethod": 4, "gravitation": [0, -9.81, 0],
                     "cflMethod": 1, "cflFactor": 1, "cflMaxTimeStepSize": 0.005,
                     "DFSPH": { "maxError": 0.05, "maxErrorV": 0.1 } },
  "Materials": [ { "id": "Fluid", "density0": 1000, "viscosityMethod": 1,
                   "Standard viscosity": { "viscosity": 0.01 } } ],
  "RigidBodies": [ { "geometryFile": "../models/UnitBox.obj", "translation": [0, 1.5, 0],
                     "scale": [4, 3, 1.5], "isDynamic": false, "isWall": true, "mapInvert": true } ],
  "FluidBlocks": [ { "denseMode": 0, "start": [-0.5, 0.0, -0.5], "end": [0.5, 1.0, 0.5],
                     "translation": [-1.45, 0.05, 0.0] } ]
})");
  return ref;
}

ChildOutcome runScript(const fs::path& dir, const std::map<std::string, std::string>& env) {
  const fs::path build = fs::path(FLOTSAM_EXE).parent_path().parent_path();
  Child child("bash", {FLOTSAM_VERSUS_SCRIPT, build.string()}, dir, env);
  return child.wait(kTimeout);
}

std::vector<std::map<std::string, std::string>> readCsv(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  const auto split = [](const std::string& s) {
    std::vector<std::string> cells;
    std::stringstream ss(s);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    return cells;
  };
  if (std::getline(in, line)) header = split(line);
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < cells.size(); ++k) row[header[k]] = cells[k];
    rows.push_back(row);
  }
  return rows;
}

double num(const std::map<std::string, std::string>& row, const std::string& key) {
  const auto it = row.find(key);
  return it == row.end() ? std::nan("") : std::stod(it->second);
}

TEST(VersusReference, ExitsTwoAndWritesNothingWithoutTheReference) {
  const fs::path dir = freshDir("unset");
  const ChildOutcome o =
      runScript(dir, {{"SPLISHSPLASH_DIR", ""}, {"RESULTS_DIR", (dir / "results").string()}});
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_NE(o.err.find("error: versus_reference.sh: SPLISHSPLASH_DIR is not set"),
            std::string::npos)
      << o.err;
  EXPECT_FALSE(fs::exists(dir / "results"));
}

TEST(VersusReference, ExitsTwoWhenTheReferenceHasNoProgram) {
  const fs::path dir = freshDir("noprogram");
  fs::create_directories(dir / "empty");
  const ChildOutcome o = runScript(dir, {{"SPLISHSPLASH_DIR", (dir / "empty").string()},
                                         {"RESULTS_DIR", (dir / "results").string()}});
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_NE(o.err.find("bin/SPHSimulator not found"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(dir / "results"));
}

// A word of a case's line (its solver, its radius) is not a case: such a
// CASES once ran nothing and wrote an empty table with exit 0.
TEST(VersusReference, ExitsTwoOnAnUnknownCase) {
  const fs::path dir = freshDir("unknowncase");
  const fs::path ref = writeStandIn(dir);
  for (const char* cases : {"dfsph", "0.025", " "}) {
    const ChildOutcome o = runScript(dir, {{"SPLISHSPLASH_DIR", ref.string()},
                                           {"RESULTS_DIR", (dir / "results").string()},
                                           {"CASES", cases}});
    EXPECT_EQ(o.code, 2) << cases << ": " << o.err;
    EXPECT_NE(o.err.find("error: versus_reference.sh: CASES"), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(dir / "results")) << cases;
  }
}

// Our settings for comparing at equal error are checked before anything
// runs, like the cases.
TEST(VersusReference, ExitsTwoOnAnOwnCflOrStiffnessOutOfRange) {
  const fs::path dir = freshDir("badsetting");
  const fs::path ref = writeStandIn(dir);
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, std::string>>{{"OURS_CFL", "0"},
                                                        {"OURS_CFL", "1.5"},
                                                        {"OURS_STIFFNESS", "abc"},
                                                        {"OURS_STIFFNESS", "-350"},
                                                        {"OURS_STIFFNESS", "inf"},
                                                        {"OURS_STIFFNESS", "nan"}}) {
    const ChildOutcome o = runScript(dir, {{"SPLISHSPLASH_DIR", ref.string()},
                                           {"RESULTS_DIR", (dir / "results").string()},
                                           {key, value}});
    EXPECT_EQ(o.code, 2) << key << "=" << value << ": " << o.err;
    EXPECT_NE(o.err.find("error: versus_reference.sh: " + key + "=" + value), std::string::npos)
        << o.err;
    EXPECT_FALSE(fs::exists(dir / "results")) << key << "=" << value;
  }
}

TEST(VersusReference, RowsCarryTheReferencesOwnTimingsAndOurRunAlternately) {
  const fs::path dir = freshDir("rows");
  const fs::path ref = writeStandIn(dir);
  const ChildOutcome o = runScript(dir, {{"SPLISHSPLASH_DIR", ref.string()},
                                         {"RESULTS_DIR", (dir / "results").string()},
                                         {"CASES", "dfsph-0.025"},
                                         {"DUR_DFSPH_025", "0.01"},
                                         {"REPEATS", "1"},
                                         {"REF_DENSITY", "0"}});
  ASSERT_EQ(o.code, 0) << o.err;
  const auto rows = readCsv(dir / "results" / "versus_reference.csv");
  ASSERT_EQ(rows.size(), 4u);  // ours and the reference, under each wait policy
  const char* policies[] = {"default", "default", "passive", "passive"};
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& r = rows[k];
    EXPECT_EQ(r.at("program"), k % 2 == 0 ? "flotsam" : "splishsplash");
    EXPECT_EQ(r.at("wait_policy"), policies[k]);
    EXPECT_EQ(r.at("case"), "dfsph-0.025");
    if (k % 2 == 1) {
      EXPECT_NEAR(num(r, "particles"), kRefParticles, 0);
      EXPECT_NEAR(num(r, "steps"), kRefSumMs / kRefAvgMs, 0);
      EXPECT_NEAR(num(r, "loop_seconds"), kRefSumMs / 1e3, kPrinted);
      EXPECT_NEAR(num(r, "ms_per_step"), kRefAvgMs, kPrinted);
      EXPECT_NEAR(num(r, "particle_steps_per_s") /
                      (kRefParticles * kRefSumMs / kRefAvgMs / (kRefSumMs / 1e3)),
                  1, kPrintedRatio);
      EXPECT_NEAR(num(r, "iterations"), kRefDensityIterations + kRefDivergenceIterations, kPrinted);
      EXPECT_NEAR(num(r, "simulated_seconds"), kRefSimulated, kPrinted);
      EXPECT_TRUE(std::isnan(num(r, "frame_density_error")));  // REF_DENSITY=0: not measured
    } else {
      // Ours: a 1 m cube at r = 25 mm on our lattice is 20³ particles.
      EXPECT_NEAR(num(r, "particles"), 8000, 0);
      EXPECT_GT(num(r, "steps"), 0);
      EXPECT_NEAR(num(r, "simulated_seconds"), 0.01, kPrinted);
      EXPECT_NEAR(num(r, "ms_per_step") * num(r, "steps") / 1e3 / num(r, "loop_seconds"), 1,
                  kPrintedRatio);
      EXPECT_LE(num(r, "loop_seconds"), num(r, "wall_seconds"));  // the loop is part of the run
    }
  }
  const std::string summary = readText(dir / "results" / "versus_reference.txt");
  EXPECT_NE(summary.find("dfsph-0.025   default"), std::string::npos) << summary;
  EXPECT_NE(summary.find("dfsph-0.025   passive"), std::string::npos) << summary;
}

}  // namespace
