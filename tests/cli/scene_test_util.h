#pragma once
// Scenes shared by the scene reader's tests (test_scene.cpp,
// test_scene_errors.cpp, test_scene_bodies.cpp): the smallest valid scene
// and scenes spliced from it, the errors of a scene that must fail, a check
// that one error line holds every part asked for, and a scratch folder.
#include <flotsam/cli/scene.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace flotsam::cli::scene_test {

// The smallest valid scene; tests splice their keys into it.
inline constexpr const char* kMinimal = R"({
  "simulation": { "particle_radius": 0.05, "duration": 0.1 },
  "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] } ] }
})";

inline std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

inline SceneResult parse(const std::string& text, std::vector<std::string> overrides = {},
                         SceneReadOptions options = {}) {
  return parseSceneText(text, "scene.json", overrides, options);
}

// The errors of a scene that must fail.
inline std::vector<std::string> errorsOf(const std::string& text,
                                         std::vector<std::string> overrides = {},
                                         SceneReadOptions options = {}) {
  const SceneResult r = parse(text, std::move(overrides), options);
  EXPECT_FALSE(r.ok()) << "the scene was accepted:\n" << text;
  EXPECT_FALSE(r.errors.empty());
  return r.errors;
}

// Whether one of `lines` holds every one of `parts`.
inline bool hasLine(const std::vector<std::string>& lines,
                    std::initializer_list<std::string> parts) {
  for (const std::string& line : lines) {
    bool all = true;
    for (const std::string& p : parts) all = all && line.find(p) != std::string::npos;
    if (all) return true;
  }
  return false;
}

#define EXPECT_ERROR(lines, ...) \
  EXPECT_TRUE(hasLine(lines, {__VA_ARGS__})) << "errors were:\n" << joined(lines)

// A scene with `simulation` members replaced by `simulationExtra` (JSON members, no braces).
inline std::string withSimulation(const std::string& members) {
  return R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1, )" + members +
         R"( }, "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] } ] } })";
}

inline std::string withFluid(const std::string& members) {
  return R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
              "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] } ], )" +
         members + " } }";
}

// A folder of this test process's own, so parallel runs of the suite (two
// build folders) never share files.
inline std::filesystem::path tempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("flotsam_test_scene_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace flotsam::cli::scene_test
