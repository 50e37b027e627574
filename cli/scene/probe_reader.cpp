// The `probes` of a scene file: names, kinds and points, each probe's
// problems reported by its index; velocity probes' three columns checked
// against the other probes' names.

#include "scene/scene_keys.h"
#include "scene/scene_limits.h"
#include "scene/scene_reader.h"

#include <map>
#include <string>

namespace flotsam::cli {

namespace {
// Most probes a scene may hold: each is asked of the fluid at every frame.
constexpr std::size_t kMaxProbes = 10000;

}  // namespace

// Reads `probes`: a name for probes.csv's header (unique, no separator or
// control characters), a kind and a point.
void readProbes(const Json& list, Diagnostics& diag, std::vector<ProbeSettings>& probes) {
  if (list.size() > kMaxProbes) {
    diag.error("probes", "holds " + std::to_string(list.size()) + " probes, more than " +
                             std::to_string(kMaxProbes));
    return;
  }
  std::map<std::string, std::size_t> firstWithName;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = indexPath("probes", i);
    const Json& p = list[i];
    if (!p.is_object()) {
      diag.error(path, "expected an object with name, kind and at, got " + describe(p));
      continue;
    }
    const std::size_t before = diag.count();
    checkKnownKeys(p, path, keys::kProbe, diag);
    const ObjectReader r(p, path, diag);
    ProbeSettings probe;
    if (const auto name =
            readListName(r, "probes", i, "it names a column of probes.csv", firstWithName, diag))
      probe.name = *name;
    if (const auto kind = r.string("kind", /*required=*/true)) {
      if (*kind == "height")
        probe.kind = ProbeKind::Height;
      else if (*kind == "pressure")
        probe.kind = ProbeKind::Pressure;
      else if (*kind == "velocity")
        probe.kind = ProbeKind::Velocity;
      else
        diag.error(r.pathOf("kind"),
                   "expected \"height\", \"pressure\" or \"velocity\", got " + quoteText(*kind));
    }
    if (const auto at = r.vec3("at", /*required=*/true)) probe.at = *at;
    if (diag.count() == before) probes.push_back(probe);
  }
  // Velocity probes take three columns, NAME_x, NAME_y and NAME_z: none may
  // be another probe's name.
  for (std::size_t i = 0; i < probes.size(); ++i) {
    if (probes[i].kind != ProbeKind::Velocity) continue;
    for (const char* axis : {"_x", "_y", "_z"})
      if (const auto it = firstWithName.find(probes[i].name + axis); it != firstWithName.end())
        diag.error(indexPath("probes", it->second) + ".name",
                   quoteText(probes[i].name + axis) + " is also a column of the velocity probe " +
                       quoteText(probes[i].name));
  }
}

}  // namespace flotsam::cli
