#pragma once
// Private to flotsam::scene: `--set KEY=VALUE` applied to a scene's JSON tree
// before it is validated, so that an overridden value meets the same checks
// as one written in the file.

#include "scene/json_reader.h"

#include <span>
#include <string>
#include <vector>

namespace flotsam::cli {

/// Applies each `KEY=VALUE` of `overrides` to `root`, in order. KEY is a
/// dotted path; a segment indexes an array when the value there is one
/// (`bodies.0.density`). Missing object keys are created. VALUE is parsed as
/// JSON, or taken as a string when it is not JSON (`solver=wcsph`). A bad
/// override (no '=', an empty key, a path through a non-object, an index out
/// of range) adds `error: --set <text>: <problem>` to `errors`; the key paths
/// of good ones are marked in `diag` so that their problems say where they
/// came from.
void applyOverrides(Json& root, std::span<const std::string> overrides,
                    std::vector<std::string>& errors, Diagnostics& diag);

}  // namespace flotsam::cli
