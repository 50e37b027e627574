#pragma once
// Private to flotsam::scene: what a run's frames are called and how its
// pictures are scaled, shared by the frame files (frame_outputs.cpp), a
// resumed run's folder (run_outputs.cpp) and view.html (viewer_outputs.cpp).

#include <flotsam/cli/scene.h>
#include <flotsam/real.h>

#include <cstdint>
#include <span>
#include <string>

namespace flotsam::cli {

/// `stem`_NNNNN.`extension`: frame `index`'s file (shared/scene-format.md, "Frames").
[[nodiscard]] std::string frameName(const char* stem, std::uint64_t index, const char* extension);

/// The region a preview frames: the container, or else the blocks, with a
/// margin of a lattice spacing.
[[nodiscard]] Aabb previewRegion(const Scene& scene);

/// The speed drawn in the hottest colour: that of a fall from the top of
/// `region` to its bottom, √(2 g H), about the fastest a sloshing fluid moves.
[[nodiscard]] Real previewSpeedScale(const Scene& scene, const Aabb& region);

/// Vectors as 3 × size() numbers.
[[nodiscard]] std::span<const Real> flat(std::span<const Vec3> v);

}  // namespace flotsam::cli
