#include "run/checkpoint.h"

#include "world/bullet_bodies.h"

#include <flotsam/coupling/bullet_state.h>
#include <flotsam/coupling/fluid_coupling.h>

namespace flotsam::cli {

namespace {
constexpr SnapshotKind kCheckpointKind = {'C', 'K', 'P', 'T'};

// What a checkpoint must come from to be resumed by this program: its
// version, the snapshot format, the precision and the compiler. A checkpoint
// of another build may continue with other bits, so it is refused.
std::string buildId() {
  return std::string("flotsam ") + FLOTSAM_VERSION + ", format " +
         std::to_string(kSnapshotVersion) + ", " + kPrecisionName + ", " + __VERSION__;
}
}  // namespace

Result<void> writeCheckpoint(const std::filesystem::path& dir, std::uint64_t sceneFingerprint,
                             const CheckpointPlace& place, const SceneWorld& world) {
  SnapshotWriter w;
  w.putString(buildId());
  w.put(sceneFingerprint);
  w.put(place.frame);
  w.put(place.time);
  w.put(place.slot);
  w.put(std::uint64_t(place.csv.size()));
  for (const RunOutputs::CsvSize& c : place.csv) {
    w.putString(c.name);
    w.put(c.bytes);
  }
  w.putBlob(place.figures);
  w.put(std::uint8_t(world.bodies ? 1 : 0));
  if (world.bodies) {
    w.putBlob(world.bodies->coupling().save());
    w.putBlob(coupling::saveBulletState(world.bodies->world(), true));
  } else {
    w.putBlob(world.world->save());
  }
  if (auto written = writeSnapshotFile(dir / kCheckpointFile, w.seal(kCheckpointKind, 0)); !written)
    return fail("cannot write the checkpoint: " + written.error());
  return {};
}

Result<CheckpointPlace> resumeCheckpoint(const std::filesystem::path& dir,
                                         std::uint64_t sceneFingerprint, SceneWorld& world) {
  const std::filesystem::path path = dir / kCheckpointFile;
  const auto refuse = [&](const std::string& why) -> Result<CheckpointPlace> {
    return fail(path.string() + ": " + why);
  };
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    return refuse(
        "no checkpoint to resume from (a run writes one with --checkpoint-every SECONDS)");
  const Result<SnapshotBytes> bytes = readSnapshotFile(path);
  if (!bytes) return refuse(bytes.error());
  const auto payload = openSnapshot(*bytes, kCheckpointKind, 0);
  if (!payload) return refuse(payload.error());
  SnapshotReader r(*payload);
  std::string build;
  std::uint64_t scene = 0, files = 0;
  r.getString(build, "build");
  r.get(scene, "scene");
  if (!r.ok()) return refuse(r.error());
  if (build != buildId())
    return refuse("written by another build (" + build + "; this is " + buildId() + ")");
  if (scene != sceneFingerprint)
    return refuse("written for another scene (another scene file or --set overrides)");
  CheckpointPlace place;
  r.get(place.frame, "frame");
  r.get(place.time, "time");
  r.get(place.slot, "slot");
  r.get(files, "files");
  if (!r.ok()) return refuse(r.error());
  if (files > 64) return refuse("corrupt: " + std::to_string(files) + " CSV files");
  place.csv.resize(std::size_t(files));
  for (RunOutputs::CsvSize& c : place.csv) {
    r.getString(c.name, "CSV file");
    r.get(c.bytes, "CSV file");
  }
  std::span<const std::byte> figures, state, bullet;
  std::uint8_t bodies = 0;
  r.getBlob(figures, "figures");
  r.get(bodies, "bodies");
  r.getBlob(state, "state");
  if (bodies == 1) r.getBlob(bullet, "Bullet");
  if (!r.ok()) return refuse(r.error());
  if (!r.atEnd()) return refuse("unread bytes at the end");
  if ((bodies == 1) != bool(world.bodies))
    return refuse(world.bodies ? "saved without bodies, this scene has bodies"
                               : "saved with bodies, this scene has none");
  place.figures.assign(figures.begin(), figures.end());
  if (world.bodies) {
    if (auto restored = world.bodies->coupling().restore(state); !restored)
      return refuse(restored.error());
    if (auto restored = coupling::restoreBulletState(world.bodies->world(), bullet); !restored)
      return refuse(restored.error());
  } else if (auto restored = world.world->restore(state); !restored) {
    return refuse(restored.error());
  }
  return place;
}

}  // namespace flotsam::cli
