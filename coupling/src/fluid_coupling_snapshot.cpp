// FluidCoupling::save and restore (fluid_coupling.h).
#include "fluid_coupling_body.h"

#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/snapshot.h>

#include <btBulletDynamicsCommon.h>

#include <cstdint>
#include <string>
#include <vector>

namespace flotsam::coupling {

// Save and restore (fluid_coupling.h): the fluid's snapshot, then what the
// coupling carries from one tick to the next. Between ticks, per body, only
// the impulses and the sub-cycled state of the last tick (the velocities
// postTick used) are the coupling's; the rest is read from Bullet anew.
namespace {
constexpr SnapshotKind kCouplingKind = {'C', 'P', 'L', 'G'};

// The settings that change what a tick does (the thread count and the task
// system do not), by name, for restore()'s comparison.
template <class Fn>
void forEachCouplingSetting(const CouplingDef& d, Fn&& fn) {
  const auto field = [&](const char* name, const auto& value) {
    SnapshotWriter one;
    one.put(value);
    fn(name, one.payload());
  };
  field("maxStepsPerTick", d.maxStepsPerTick);
  field("tickBudgetSeconds", d.tickBudgetSeconds);
  field("budgetCfl", d.budgetCfl);
  field("budgetMaxIterations", d.budgetMaxIterations);
  field("leakGuard", std::uint8_t(d.leakGuard));
  field("strongCoupling", std::uint8_t(d.strongCoupling));
  field("addedMass", d.addedMass);
}

void getFlag(SnapshotReader& r, bool& b, const char* what) {
  std::uint8_t v = 0;
  if (!r.get(v, what)) return;
  if (v > 1) r.fail(what, "not a boolean");
  b = v == 1;
}

// The fields of a tick's figures and of the report that a snapshot keeps,
// in one list for save and restore: fn(field of each of `t`...).
template <class Fn, class... T>
void forEachTickField(Fn&& fn, T&... t) {
  fn(t.tick...);
  fn(t.fluidSteps...);
  fn(t.stepsWanted...);
  fn(t.solverIterations...);
  fn(t.wallSeconds...);
  fn(t.budgetBound...);
  fn(t.overBudget...);
  fn(t.wallBound...);
  fn(t.slowMotion...);
  fn(t.fluidAdvanced...);
  fn(t.shortfall...);
  fn(t.fluidBehind...);
  fn(t.blewUp...);
  fn(t.missedTicks...);
  fn(t.awakeParticles...);
}
}  // namespace

// The state of a registered body that a snapshot keeps beyond its layout
// (alive, generation, set, samples: checked, not restored), in one list for
// save, restore and the copy into the live bodies: fn(field of each of b...).
template <class Fn, class... B>
void FluidCoupling::forEachBodyState(Fn&& fn, B&... b) {
  fn(b.impulse...);
  fn(b.angularImpulse...);
  fn(b.tickImpulse...);
  fn(b.tickAngularImpulse...);
  fn(b.touched...);
  fn(b.x0...);
  fn(b.x1...);
  fn(b.v1...);
  fn(b.w1...);
  fn(b.vTick...);
  fn(b.wTick...);
  fn(b.q0...);
  fn(b.q1...);
  // The watch: where the last tick left the body (a restored body that
  // lands elsewhere is a jump).
  fn(b.seen...);
  fn(b.expectValid...);
  fn(b.expectX...);
  fn(b.expectQ...);
  fn(b.expectSlack...);
  fn(b.jumpVelocity...);
  fn(b.energyKnown...);
  fn(b.licensedEnergy...);
  fn(b.seenEnergy...);
}

SnapshotBytes FluidCoupling::save(std::uint64_t fingerprint) const {
  SnapshotWriter w;
  const auto put = [&](const auto& v) { w.putField(v); };
  w.putBlob(m_fluid->save(fingerprint));
  forEachCouplingSetting(m_def, [&](const char*, const SnapshotBytes& b) { w.putBlob(b); });
  w.put(std::uint64_t(m_bodies->size()));
  for (const Body& b : *m_bodies) {
    put(b.alive);
    w.put(b.generation);
    w.put(b.set);
    put(b.samples);
    forEachBodyState(put, b);
  }
  w.put(m_report.fluidSteps);
  w.put(m_report.missedTicks);
  w.put(m_report.flags);
  putStepStats(w, m_report.last);
  w.put(m_report.failedAt);
  w.put(m_times.fluidSeconds);
  w.put(m_times.couplingSeconds);
  forEachTickField(put, m_tick);
  put(m_preTickRan);
  w.put(m_secondsPerStep);
  w.put(m_secondsPerIteration);
  w.put(m_budgetStepScale);
  put(m_diverged);
  w.put(m_window);
  // The blow-up check's memory.
  w.put(m_highest);
  w.put(m_fluidStart);
  w.put(std::uint64_t(m_fluidCounted));
  return w.seal(kCouplingKind, fingerprint);
}

Result<void> FluidCoupling::restore(std::span<const std::byte> bytes, std::uint64_t fingerprint) {
  auto refuse = [](const std::string& why) -> Result<void> { return fail(why); };
  const auto payload = openSnapshot(bytes, kCouplingKind, fingerprint);
  if (!payload) return refuse(payload.error());
  SnapshotReader r(*payload);
  std::span<const std::byte> fluid;
  r.getBlob(fluid, "fluid");
  std::string setting;
  forEachCouplingSetting(m_def, [&](const char* name, const SnapshotBytes& mine) {
    std::span<const std::byte> saved;
    if (r.getBlob(saved, name) && setting.empty() &&
        !std::equal(saved.begin(), saved.end(), mine.begin(), mine.end()))
      setting = name;
  });
  if (!r.ok()) return refuse(r.error());
  if (!setting.empty())
    return refuse("coupling settings differ: CouplingDef::" + setting +
                  " is not the one the state was saved with");
  std::uint64_t slots = 0;
  r.get(slots, "bodies");
  if (!r.ok()) return refuse(r.error());
  if (slots != m_bodies->size())
    return refuse("bodies differ: saved with " + std::to_string(slots) + " body slots, this " +
                  "coupling has " + std::to_string(m_bodies->size()));
  std::vector<Body> loaded(m_bodies->size());
  for (std::size_t i = 0; i < loaded.size(); ++i) {
    Body& b = loaded[i];
    std::uint64_t samples = 0;
    getFlag(r, b.alive, "body alive");
    r.get(b.generation, "body generation");
    r.get(b.set, "body set");
    r.get(samples, "body samples");
    forEachBodyState([&](auto& v) { r.getField(v, "body state"); }, b);
    if (!r.ok()) return refuse(r.error());
    const Body& mine = (*m_bodies)[i];
    const std::string where = "bodies differ: body " + std::to_string(i + 1) + ": ";
    if (b.alive != mine.alive)
      return refuse(where + (b.alive ? "registered when saved, not in this coupling"
                                     : "not registered when saved, registered in this coupling"));
    if (!b.alive) continue;
    if (b.generation != mine.generation || !(b.set == mine.set))
      return refuse(where + "registered in another order (another handle or boundary set)");
    if (samples != mine.samples)
      return refuse(where + "saved with " + std::to_string(samples) + " samples, this one has " +
                    std::to_string(mine.samples) + " (another shape)");
  }
  CouplingReport report;
  CouplingTimes times;
  TickStats tick;
  bool preTickRan = false, diverged = false;
  double secondsPerStep = 0, window = 0;
  r.get(report.fluidSteps, "report");
  r.get(report.missedTicks, "report");
  r.get(report.flags, "report");
  getStepStats(r, report.last);
  r.get(report.failedAt, "report");
  r.get(times.fluidSeconds, "times");
  r.get(times.couplingSeconds, "times");
  forEachTickField([&](auto& v) { r.getField(v, "tick"); }, tick);
  getFlag(r, preTickRan, "tick state");
  double secondsPerIteration = 0;
  r.get(secondsPerStep, "budget");
  r.get(secondsPerIteration, "budget");
  double budgetStepScale = 1;
  r.get(budgetStepScale, "budget");
  getFlag(r, diverged, "diverged");
  r.get(window, "averaging window");
  double highest = 0, fluidStart = 0;
  r.get(highest, "blow-up check");
  r.get(fluidStart, "blow-up check");
  std::uint64_t fluidCounted = 0;
  r.get(fluidCounted, "blow-up check");
  if (!r.ok()) return refuse(r.error());
  if (!r.atEnd()) return refuse("unread bytes at the end of the coupling's state");
  if (preTickRan) return refuse("saved inside a Bullet tick (save between stepSimulation calls)");
  if (!(budgetStepScale >= kMinBudgetStepScale && budgetStepScale <= 1))
    return refuse("budget step scale " + std::to_string(budgetStepScale) + " outside [" +
                  std::to_string(kMinBudgetStepScale) + ", 1]");
  // The fluid last: it checks its own settings and sets, and changes
  // nothing when it refuses.
  if (auto restored = m_fluid->restore(fluid, fingerprint); !restored) return restored;
  for (std::size_t i = 0; i < loaded.size(); ++i) {
    Body& mine = (*m_bodies)[i];
    if (!mine.alive) continue;
    forEachBodyState([](auto& to, const auto& from) { to = from; }, mine, loaded[i]);
  }
  m_highest = highest;
  m_fluidStart = fluidStart;
  m_fluidCounted = std::size_t(fluidCounted);
  m_report = report;
  m_times = times;
  m_tick = tick;
  m_preTickRan = preTickRan;
  m_secondsPerStep = secondsPerStep;
  m_secondsPerIteration = secondsPerIteration;
  m_budgetStepScale = budgetStepScale;
  m_diverged = diverged;
  m_window = window;
  return {};
}

}  // namespace flotsam::coupling
