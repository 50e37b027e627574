#pragma once
// Private to flotsam::scene: the validated conversion of a scene's JSON tree
// into a Scene, split by section (scene_reader.cpp: the top level,
// simulation, fluid, container and the checks across them;
// body_reader.cpp: the bodies; probe_reader.cpp: the probes).

#include <flotsam/cli/scene.h>

#include "scene/json_reader.h"

namespace flotsam::cli {

/// Fills `scene` from `root`, reporting every problem to `diag`. `scene.name`,
/// `sourceName` and `baseDir` are set by the caller (name as the default).
void readScene(const Json& root, const SceneReadOptions& options, Diagnostics& diag, Scene& scene);

/// Reads the `bodies` array at `path` into `bodies`, reporting problems.
/// Mesh files are resolved against `baseDir` and must be readable.
void readBodies(const Json& array, std::string_view path, const std::filesystem::path& baseDir,
                Diagnostics& diag, std::vector<BodySettings>& bodies);

/// Reads the `probes` array into `probes`, reporting problems; a probe with
/// a problem is left out.
void readProbes(const Json& list, Diagnostics& diag, std::vector<ProbeSettings>& probes);

}  // namespace flotsam::cli
