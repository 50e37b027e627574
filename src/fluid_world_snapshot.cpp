// FluidWorld::save and restore (fluid_world.h): what decides the world's
// future, in the snapshot format (snapshot.h). The per-particle arrays come
// from WorldState::forEachParticleArray, so that a new one is one line there.
#include <flotsam/fluid_world.h>

#include "world_state.h"

#include <algorithm>
#include <cstring>
#include <string_view>

namespace flotsam {

namespace {
constexpr SnapshotKind kFluidKind = {'F', 'L', 'U', 'D'};

// The settings, by name, each as its bytes: saved to be compared on
// restore, so that a snapshot is refused by a world it would not continue.
template <class Fn>
void forEachSetting(const FluidDef& d, Fn&& fn) {
  const auto field = [&](const char* name, const auto& value) {
    SnapshotWriter one;
    one.put(value);
    fn(name, one.payload());
  };
  const auto box = [&](const char* name, const std::optional<Aabb>& value) {
    SnapshotWriter one;
    one.put(std::uint8_t(value ? 1 : 0));
    if (value) one.put(*value);
    fn(name, one.payload());
  };
  field("particle_radius", d.particleRadius);
  field("kernel", d.kernel);
  {
    SnapshotWriter one;
    one.putString(d.solver);
    fn("solver", one.payload());
  }
  field("rest_density", d.restDensity);
  field("viscosity", d.viscosity);
  {
    SnapshotWriter one;
    one.putString(d.viscositySolver);
    fn("viscosity_solver", one.payload());
  }
  field("viscosity_max_error", d.viscosityMaxError);
  field("viscosity_max_iterations", d.viscosityMaxIterations);
  field("sleep", std::uint8_t(d.sleep ? 1 : 0));
  {
    SnapshotWriter one;
    one.put(std::uint64_t(d.emitters.size()));
    for (const EmitterDef& e : d.emitters) {
      one.put(e.center);
      one.put(e.normal);
      one.put(e.shape);
      one.put(e.radius);
      one.put(e.width);
      one.put(e.height);
      one.put(e.speed);
      one.put(e.start);
      one.put(e.stop);
    }
    fn("emitters", one.payload());
  }
  {
    SnapshotWriter one;
    one.put(std::uint64_t(d.drains.size()));
    for (const DrainDef& drain : d.drains) {
      one.put(drain.shape);
      one.put(drain.box);
      one.put(drain.point);
      one.put(drain.normal);
    }
    fn("drains", one.payload());
  }
  field("boundary_viscosity", d.boundaryViscosity);
  if (d.artificialViscosity > 0) field("artificial_viscosity", d.artificialViscosity);
  field("surface_tension", d.surfaceTension);
  if (d.surfaceTensionModel != kDefaultSurfaceTensionModel) {
    SnapshotWriter one;
    one.putString(d.surfaceTensionModel);
    fn("surface_tension_model", one.payload());
  }
  field("stiffness", d.stiffness);
  field("expected_speed", d.expectedSpeed);
  field("max_density_error", d.maxDensityError);
  field("max_divergence_error", d.maxDivergenceError);
  field("max_iterations", d.maxIterations);
  field("cfl", d.cfl);
  field("dt_max", d.dtMax);
  field("fixed_dt", d.fixedDt);
  box("domain", d.domain);
  box("confinement", d.confinement);
  field("escape_fraction", d.escapeFraction);
  field("reorder_interval", d.reorderInterval);
  // An optional group of settings: a flag, then its fields when set.
  auto optional = [&](const char* name, const auto& settings, auto&& putFields) {
    SnapshotWriter one;
    one.put(std::uint8_t(settings ? 1 : 0));
    if (settings) putFields(one, *settings);
    fn(name, one.payload());
  };
  optional("air_drag", d.airDrag, [](SnapshotWriter& one, const AirDragDef& air) {
    one.put(air.airDensity);
    one.put(air.airViscosity);
    one.put(air.wind);
    one.put(air.liquidSurfaceTension);
    one.put(air.liquidViscosity);
  });
  optional("vorticity", d.vorticity, [](SnapshotWriter& one, const VorticityDef& vort) {
    one.put(vort.coefficient);
    one.put(vort.inertia);
    one.put(vort.angularViscosity);
  });
}

void putBool(SnapshotWriter& w, bool b) { w.put(std::uint8_t(b ? 1 : 0)); }
bool getBool(SnapshotReader& r, bool& b, const char* what) {
  std::uint8_t v = 0;
  if (!r.get(v, what)) return false;
  if (v > 1) return r.fail(what, "not a boolean");
  b = v == 1;
  return true;
}

void putSlot(SnapshotWriter& w, const BoundarySlot& set) {
  putBool(w, set.alive);
  w.put(set.generation);
  w.put(std::uint8_t(set.motion == BoundaryMotion::Rigid ? 1 : 0));
  putBool(w, set.reportLoad);
  w.putVector(set.local);
  w.putVector(set.volume);
  w.putVector(set.world);
  const RigidState& st = set.state;
  w.put(st.rotation);
  w.put(st.translation);
  w.put(st.linearVelocity);
  w.put(st.angularVelocity);
  w.put(st.inverseMass);
  w.put(st.inverseInertia);
  w.put(st.externalAcceleration);
  w.put(st.externalAngularAcceleration);
  w.put(set.localBounds);
  w.put(set.load.force);
  w.put(set.load.torque);
  w.put(std::uint64_t(set.load.contacts));
  w.put(std::uint64_t(set.load.particles));
  putBool(w, set.active);
}

bool getSlot(SnapshotReader& r, BoundarySlot& set) {
  std::uint8_t motion = 0;
  std::uint64_t contacts = 0, particles = 0;
  RigidState& st = set.state;
  const bool ok =
      getBool(r, set.alive, "boundary alive") && r.get(set.generation, "boundary generation") &&
      r.get(motion, "boundary motion") && getBool(r, set.reportLoad, "boundary report_load") &&
      r.getVector(set.local, "boundary samples") && r.getVector(set.volume, "boundary volumes") &&
      r.getVector(set.world, "boundary world samples") && r.get(st.rotation, "boundary rotation") &&
      r.get(st.translation, "boundary translation") &&
      r.get(st.linearVelocity, "boundary velocity") &&
      r.get(st.angularVelocity, "boundary angular velocity") &&
      r.get(st.inverseMass, "boundary inverse mass") &&
      r.get(st.inverseInertia, "boundary inverse inertia") &&
      r.get(st.externalAcceleration, "boundary external acceleration") &&
      r.get(st.externalAngularAcceleration, "boundary external angular acceleration") &&
      r.get(set.localBounds, "boundary bounds") && r.get(set.load.force, "boundary load") &&
      r.get(set.load.torque, "boundary load") && r.get(contacts, "boundary contacts") &&
      r.get(particles, "boundary particles") && getBool(r, set.active, "boundary active");
  if (!ok) return false;
  if (motion > 1) return r.fail("boundary motion", "unknown motion");
  set.motion = motion == 1 ? BoundaryMotion::Rigid : BoundaryMotion::Static;
  set.load.contacts = std::size_t(contacts);
  set.load.particles = std::size_t(particles);
  return true;
}

// Why the saved set `saved` cannot stand for this world's `mine` (slot
// `index`); empty when it can: same life, generation (so every handle the
// owner keeps names the same set), motion and samples, bit for bit.
std::string layoutDifference(std::size_t index, const BoundarySlot& saved,
                             const BoundarySlot& mine) {
  const std::string where = "boundary set " + std::to_string(index + 1) + ": ";
  if (saved.alive != mine.alive)
    return where + (saved.alive ? "saved live, removed or never added in this world"
                                : "removed when saved, live in this world");
  if (!saved.alive) return {};
  if (saved.generation != mine.generation)
    return where + "saved at generation " + std::to_string(saved.generation) +
           ", this world's is " + std::to_string(mine.generation) +
           " (removed and re-added in another order)";
  if (saved.motion != mine.motion) return where + "static in one world, rigid in the other";
  if (saved.local.size() != mine.local.size())
    return where + "saved with " + std::to_string(saved.local.size()) +
           " samples, this world's has " + std::to_string(mine.local.size());
  for (std::size_t k = 0; k < saved.local.size(); ++k)
    if (std::memcmp(static_cast<const void*>(&saved.local[k]),
                    static_cast<const void*>(&mine.local[k]), sizeof(Vec3)) != 0)
      return where + "sample " + std::to_string(k) + " differs (another shape or sampling)";
  return {};
}
}  // namespace

namespace {
// A step's figures, field by field (not as bytes: the struct's padding would
// make two saves of the same state differ), in one list for both ways.
template <class Fn, class S>
void forEachStepField(Fn&& fn, S& s) {
  fn(s.dt);
  fn(s.solverIterations);
  fn(s.divergenceIterations);
  fn(s.avgDensityError);
  fn(s.maxDensityError);
  fn(s.maxSpeed);
  fn(s.kineticEnergy);
  fn(s.escapedParticles);
  fn(s.rescuedParticles);
  fn(s.activeBoundaryParticles);
  fn(s.flags);
  fn(s.times.search);
  fn(s.times.density);
  fn(s.times.nonPressure);
  fn(s.times.pressure);
  fn(s.times.integrate);
  fn(s.viscosityIterations);
  fn(s.emittedParticles);
  fn(s.drainedParticles);
  fn(s.awakeParticles);
}
}  // namespace

void putStepStats(SnapshotWriter& w, const StepStats& s) {
  forEachStepField([&](const auto& v) { w.putField(v); }, s);
}
void getStepStats(SnapshotReader& r, StepStats& s) {
  forEachStepField([&](auto& v) { r.getField(v, "step figures"); }, s);
}

SnapshotBytes FluidWorld::save(std::uint64_t fingerprint) const {
  SnapshotWriter w;
  forEachSetting(m_def, [&](const char*, const SnapshotBytes& bytes) { w.putBlob(bytes); });
  w.put(m_mass);
  w.put(m_stiffness);
  w.put(m_time);
  w.put(m_steps);
  // Gravity is state: a coupled world follows its Bullet world's (setGravity).
  w.put(m_def.gravity);
  WorldState& s = *m_s;
  s.forEachParticleArray([&](const char*, const auto& array) { w.putVector(array); });
  w.put(s.nextId);
  w.put(s.emittedParticles);
  w.put(s.drainedParticles);
  w.put(std::uint64_t(s.awakeCount));
  for (const EmitterRun& run : s.emitters) w.put(run.layersDue);
  putBool(w, s.staticVolumesDirty);
  putBool(w, s.anyLoadReported);
  w.put(s.naturalDt);
  w.put(s.fluidBounds);
  w.put(std::uint64_t(s.sets.size()));
  for (const BoundarySlot& set : s.sets) putSlot(w, set);
  return w.seal(kFluidKind, fingerprint);
}

Result<void> FluidWorld::restore(std::span<const std::byte> bytes, std::uint64_t fingerprint) {
  auto refuse = [](const std::string& why) -> Result<void> { return fail(why); };
  const auto payload = openSnapshot(bytes, kFluidKind, fingerprint);
  if (!payload) return refuse(payload.error());
  SnapshotReader r(*payload);

  std::string settings;
  forEachSetting(m_def, [&](const char* name, const SnapshotBytes& mine) {
    std::span<const std::byte> saved;
    if (!r.getBlob(saved, name)) return;
    if (settings.empty() &&
        (saved.size() != mine.size() || !std::equal(saved.begin(), saved.end(), mine.begin())))
      settings = name;
  });
  if (!r.ok()) return refuse(r.error());
  if (!settings.empty())
    return refuse("settings differ: " + settings + " is not the one the state was saved with");

  Real mass = 0, stiffness = 0;
  double time = 0;
  std::uint64_t steps = 0;
  r.get(mass, "particle mass");
  r.get(stiffness, "stiffness");
  r.get(time, "time");
  r.get(steps, "steps");
  Vec3 gravity = Vec3::Zero();
  r.get(gravity, "gravity");
  WorldState loaded;
  loaded.spinning = m_s->spinning;  // the settings above agree on the vorticity model
  std::size_t count = 0;
  std::string ragged;
  loaded.forEachParticleArray([&](const char* name, auto& array) {
    if (!r.getVector(array, name)) return;
    if (std::string(name) == "x") count = array.size();
    if (array.size() != count && ragged.empty()) ragged = name;
  });
  if (!r.ok()) return refuse(r.error());
  if (!ragged.empty())
    return refuse(std::string("particle array ") + ragged + " has another length than x");
  std::uint64_t awake = 0;
  r.get(loaded.nextId, "next id");
  r.get(loaded.emittedParticles, "emitted particles");
  r.get(loaded.drainedParticles, "drained particles");
  r.get(awake, "awake particles");
  std::vector<std::uint64_t> layersDue(m_s->emitters.size(), 0);
  for (std::uint64_t& due : layersDue) r.get(due, "emitter layers");
  if (r.ok() && !(gravity.allFinite())) return refuse("gravity: not finite");
  if (r.ok() && awake > count) return refuse("awake particles: more than the particles");
  getBool(r, loaded.staticVolumesDirty, "static volumes");
  getBool(r, loaded.anyLoadReported, "load reported");
  r.get(loaded.naturalDt, "natural dt");
  r.get(loaded.fluidBounds, "fluid bounds");
  std::uint64_t slots = 0;
  r.get(slots, "boundary sets");
  if (!r.ok()) return refuse(r.error());
  WorldState& s = *m_s;
  if (slots != s.sets.size())
    return refuse("boundary sets differ: saved with " + std::to_string(slots) +
                  " slots, this world has " + std::to_string(s.sets.size()));
  std::vector<BoundarySlot> sets(s.sets.size());
  for (std::size_t i = 0; i < sets.size(); ++i) {
    if (!getSlot(r, sets[i])) return refuse(r.error());
    const std::string layout = layoutDifference(i, sets[i], s.sets[i]);
    if (!layout.empty()) return refuse("boundary sets differ: " + layout);
  }
  if (!r.atEnd()) return refuse("unread bytes at the end of the state");
  if (!(mass == m_mass))
    return refuse("settings differ: the particle mass (another kernel or lattice sum)");

  // Everything checked: nothing above touched the world.
  m_stiffness = stiffness;
  m_time = time;
  m_steps = steps;
  m_def.gravity = gravity;
  s.nextId = loaded.nextId;
  s.emittedParticles = loaded.emittedParticles;
  s.drainedParticles = loaded.drainedParticles;
  s.awakeCount = std::size_t(awake);
  for (std::size_t e = 0; e < layersDue.size(); ++e) s.emitters[e].layersDue = layersDue[e];
  s.forEachParticleArray([&](const char* name, auto& array) {
    loaded.forEachParticleArray([&](const char* other, auto& from) {
      if constexpr (std::is_same_v<decltype(array), decltype(from)>)
        if (std::string_view(name) == other) array.swap(from);
    });
  });
  s.staticVolumesDirty = loaded.staticVolumesDirty;
  s.anyLoadReported = loaded.anyLoadReported;
  s.naturalDt = loaded.naturalDt;
  s.fluidBounds = loaded.fluidBounds;
  for (std::size_t i = 0; i < sets.size(); ++i) {
    BoundarySlot& mine = s.sets[i];
    // The adhesion is the set's setting, as its samples are: this world's.
    const Real adhesion = mine.adhesion;
    if (mine.alive) mine = std::move(sets[i]);
    mine.adhesion = adhesion;
  }
  // A pressure average in progress starts anew (WorldState::pressureSum).
  if (s.averagingPressure) startPressureAverage();
  return {};
}

Result<void> FluidWorld::saveFile(const std::filesystem::path& path,
                                  std::uint64_t fingerprint) const {
  return writeSnapshotFile(path, save(fingerprint));
}

Result<void> FluidWorld::restoreFile(const std::filesystem::path& path, std::uint64_t fingerprint) {
  const Result<SnapshotBytes> bytes = readSnapshotFile(path);
  if (!bytes) return fail(path.string() + ": " + bytes.error());
  if (auto restored = restore(*bytes, fingerprint); !restored)
    return fail(path.string() + ": " + restored.error());
  return {};
}

}  // namespace flotsam
