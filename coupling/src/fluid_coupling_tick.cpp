// FluidCoupling's tick (fluid_coupling.h): the pre-tick that advances the
// fluid by Bullet's tick in CFL-limited steps under the frame budget (the
// step cap, the wall budget, the shortening of steps left too compressed,
// the blow-up bound), and the post-tick that carries Bullet's contact
// response over to the sub-cycled bodies.
#include "fluid_coupling_body.h"
#include "fluid_coupling_registry.h"
#include "invariants.h"

#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/fluid_coupling.h>

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace flotsam::coupling {

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace

double FluidCoupling::blowUpSpeed(double bodySpeed) {
  if (m_fluid->def().domain || m_fluid->particleCount() == 0) return 0;
  const Vec3 g = m_fluid->def().gravity;
  const Vec3 up = g.squaredNorm() > 0 ? Vec3(-g.normalized()) : Vec3::UnitY();
  double low = std::numeric_limits<double>::max(), high = std::numeric_limits<double>::lowest();
  double v0 = 0;
  for (const Vec3& x : m_fluid->positions()) {
    const double u = double(up.dot(x));
    low = std::min(low, u);
    high = std::max(high, u);
  }
  if (m_fluidStart < 0) {
    // The energy the fluid starts with: its height and its speed.
    for (const Vec3& v : m_fluid->velocities()) v0 = std::max(v0, double(v.norm()));
    m_fluidStart = v0;
  }
  // The highest point counts where the fluid started and where particles
  // were added (emitters, the game's own), never where the fluid has since
  // been thrown: a blow-up throws water up as fast as it speeds it up, so a
  // bound that followed the highest water ever held (20 √(2 g h) for water
  // at v reaching h = v²/2g: 20 v) would grow with the blow-up and never
  // catch it.
  const std::size_t count = m_fluid->particleCount();
  if (count > m_fluidCounted || m_highest < -1e299) m_highest = std::max(m_highest, high);
  m_fluidCounted = count;
  if (!std::isfinite(low) || !std::isfinite(m_highest)) return 0;  // the step's own flags say so
  // Energy: no particle gets faster than a fall from the highest point the
  // fluid started or was added at to the lowest held now, its start speed,
  // an emitter's or a body's give.
  const double fall = 2 * double(g.norm()) * std::max(0.0, m_highest - low);
  double start = m_fluidStart;  // with the emitters' jets, which start fast
  for (const EmitterDef& e : m_fluid->def().emitters) start = std::max(start, double(e.speed));
  const double v = std::sqrt(fall + start * start + bodySpeed * bodySpeed);
  return kBlowUpFactor * std::max(v, kMinExpectedSpeed);
}

void FluidCoupling::adaptBudgetStep(const StepStats& stats, bool budgeted) {
  // The compression measured at the step's start is what the step before
  // left: DFSPH's solves predict the density linearly in dt and may call a
  // long step converged that leaves the water compressed, so the measure,
  // not the solver's verdict, sets the length.
  const double allowed = kBudgetErrorFactor * double(m_fluid->def().maxDensityError);
  if (budgeted && stats.avgDensityError > allowed) {
    const double shorten = std::min(0.5, std::sqrt(allowed / stats.avgDensityError));
    m_budgetStepScale = std::max(kMinBudgetStepScale, m_budgetStepScale * shorten);
  } else if (stats.avgDensityError < allowed / 2) {
    m_budgetStepScale = std::min(1.0, m_budgetStepScale * kBudgetStepRecovery);
  }
  FLOTSAM_ASSERT(m_budgetStepScale >= kMinBudgetStepScale && m_budgetStepScale <= 1,
                 "the budget's step scale stays within [kMinBudgetStepScale, 1]");
}

void FluidCoupling::measureStepCost(double stepSeconds, long long iterations) {
  if (m_tick.fluidSteps == 0) return;
  // The cost per step and per solver iteration (a step's whole cost over
  // its iterations: an overestimate, on the safe side), smoothed over
  // ticks (a quarter weight for the newest), on the budget's clock.
  const double perStep = stepSeconds / m_tick.fluidSteps;
  m_secondsPerStep = m_secondsPerStep > 0 ? 0.75 * m_secondsPerStep + 0.25 * perStep : perStep;
  if (iterations > 0) {
    const double perIteration = stepSeconds / double(iterations);
    m_secondsPerIteration = m_secondsPerIteration > 0
                                ? 0.75 * m_secondsPerIteration + 0.25 * perIteration
                                : perIteration;
  }
}

void FluidCoupling::preTick(btDynamicsWorld& world, double tick) {
  if (!checkFluid() || !checkWorld()) {
    if (m_prevPre) m_prevPre(&world, btScalar(tick));
    return;
  }
  const auto tickStart = Clock::now();
  // The budget's clock: the game's (CouplingDef::clock) or the steady one.
  const auto now = [this] {
    return m_def.clock ? m_def.clock()
                       : std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
  };
  const double budgetStart = now();
  double fluidSeconds = 0;
  m_preTickRan = true;
  const std::uint64_t missed = m_tick.missedTicks;
  const double behind = m_tick.fluidBehind;
  const bool wasSlow = m_tick.slowMotion;
  m_tick = TickStats{};
  m_tick.tick = tick;
  m_tick.missedTicks = missed;
  m_tick.fluidBehind = behind;
  if (CallbackPeek::post(world) != &postTickCallback) {
    // A post-tick callback (a game's contact hook) installed after the
    // coupling: chained again now, so this tick's post-tick is still ours.
    m_prevPost = CallbackPeek::post(world);
    installCallbacks();
    message(MessageKind::CallbackReplaced,
            "a post-tick callback was installed after the coupling: the coupling chained it "
            "after its own (install your callbacks before creating the coupling)");
  }
  // A FluidQuery made on another thread during the tick is refused, not
  // answered from particles the watch or the leak guard is moving.
  std::optional<FluidWorld::QueryHold> hold;
  hold.emplace(m_fluid->holdQueriesOff());
  watchBodies(tick);
  watchTanks();
  m_times.watchSeconds += secondsSince(tickStart);
  for (Body& b : *m_bodies) {
    b.tickImpulse.setZero();
    b.tickAngularImpulse.setZero();
  }
  double stepSeconds = 0;    // s on the budget clock, the tick's steps
  long long iterations = 0;  // solver iterations of the tick's steps
  if (!m_diverged && tick > 0) {
    double bodySpeed = 0;  // m/s: the fastest point of any body
    std::vector<LiveBody> live = gatherLiveBodies(tick, bodySpeed);
    FLOTSAM_ASSERT(live.size() <= m_bodies->size(), "a live body is a registered one");

    // The frame budget: a cap on this tick's steps, from maxStepsPerTick
    // and from the wall budget at the cost per step measured so far.
    int cap = m_def.maxStepsPerTick;
    if (m_def.tickBudgetSeconds > 0 && m_secondsPerStep > 0) {
      const double affordable = std::floor(m_def.tickBudgetSeconds / m_secondsPerStep);
      const int byTime = int(std::clamp(affordable, 1.0, 1e6));
      cap = cap > 0 ? std::min(cap, byTime) : byTime;
    }
    StepContext ctx;
    ctx.tasks = m_def.tasks;
    ctx.threads = m_threads;
    {
      const double own = m_fluid->nextTimeStep();
      m_tick.stepsWanted = own > 0 ? int(std::min(1e9, std::ceil(tick / own - 1e-9))) : 0;
      FLOTSAM_ASSERT(cap >= 0 && m_tick.stepsWanted >= 0, "a step cap and a step count");
      if (cap > 0 && m_tick.stepsWanted > cap) {
        m_tick.budgetBound = true;
        ctx.stretchCfl = m_def.budgetCfl;
        ctx.maxIterations = m_def.budgetMaxIterations;
      }
    }
    const double budgetDt = cap > 0 ? tick / cap : 0;
    const double blowUp = blowUpSpeed(bodySpeed);
    // The wall budget: no step is started that would end past this, s after
    // budgetStart (the tick's first step aside: the fluid must advance).
    const double wallLimit = kTickBudgetSlack * m_def.tickBudgetSeconds;
    double lastStepSeconds = 0;  // s on the budget clock, the tick's last step

    double elapsed = 0;
    while (elapsed < tick * (1 - 1e-9)) {
      // The cap's steps did not cover the tick: the rest is dropped.
      if (cap > 0 && m_tick.fluidSteps >= cap) break;
      const double stepStartBudget = now();
      const double used = stepStartBudget - budgetStart;
      if (wallLimit > 0 && m_tick.fluidSteps > 0 &&
          used + std::max(lastStepSeconds, m_secondsPerStep) > wallLimit) {
        m_tick.wallBound = true;
        break;
      }
      poseBodiesForStep(live);
      // Split what is left of the tick evenly rather than leaving a sliver.
      // Under the budget the steps are stretched to budgetDt at most.
      const double remaining = tick - elapsed;
      StepContext free = ctx;
      free.dtLimit = 0;
      double next = m_fluid->nextTimeStep(free);
      if (m_tick.budgetBound) next = std::min(next, budgetDt);
      const double split = std::ceil(remaining / next - 1e-9);
      const int left = cap - m_tick.fluidSteps;
      if (cap > 0 && split > left) {
        // More steps than the cap leaves (the budget's stretched step is
        // short of tick / cap, or the fluid sped up within the tick):
        // stretched at budgetCfl, each step the CFL-safe one at most, never
        // longer; what the cap's steps do not cover is dropped (slow motion).
        if (!m_tick.budgetBound) {
          m_tick.budgetBound = true;
          ctx.stretchCfl = m_def.budgetCfl;
          ctx.maxIterations = m_def.budgetMaxIterations;
          free = ctx;
          free.dtLimit = 0;
        }
        ctx.dtLimit = std::min(m_fluid->nextTimeStep(free), remaining / left);
      } else {
        ctx.dtLimit = remaining / split;
      }
      StepContext run = ctx;
      // A budget's cut solves left too much compression: a shorter step.
      // Never shorter than the fluid's own step, which its solves hold.
      if (m_budgetStepScale < 1) {
        const double own = std::min(next, m_fluid->nextTimeStep());
        run.dtLimit = std::min(run.dtLimit, std::max(own, m_budgetStepScale * next));
      }
      if (wallLimit > 0 && m_secondsPerIteration > 0) {
        // One step within the wall budget too: its solves capped at the
        // iterations the time left affords (two solves a DFSPH step, and the
        // implicit viscosity's).
        const double solves = m_fluid->def().viscositySolver == "implicit" ? 3 : 2;
        const double afford = std::floor((wallLimit - used) / m_secondsPerIteration / solves);
        const int byWall = int(std::clamp(afford, double(kMinBudgetIterations), 1e6));
        if (byWall < m_fluid->def().maxIterations)
          run.maxIterations = run.maxIterations > 0 ? std::min(run.maxIterations, byWall) : byWall;
      }
      const auto stepStart = Clock::now();
      StepStats stats = m_fluid->step(run);
      fluidSeconds += secondsSince(stepStart);
      elapsed += stats.dt;
      ++m_report.fluidSteps;
      ++m_tick.fluidSteps;
      m_tick.solverIterations += stats.solverIterations;
      m_tick.awakeParticles = stats.awakeParticles;
      adaptBudgetStep(stats, m_tick.budgetBound || run.maxIterations > 0);
      m_report.flags |= stats.flags;
      if (!(stats.dt > 0)) m_report.flags |= kStepDtCollapsed;  // no progress: never loop forever
      if (blowUp > 0 && stats.maxSpeed > blowUp) {
        // No domain to escape from: speeds no drop, jet or body can give.
        m_tick.blewUp = true;
        message(MessageKind::FluidBlewUp,
                "fluid at " + std::to_string(stats.maxSpeed) + " m/s, beyond " +
                    std::to_string(blowUp) + " m/s (" + std::to_string(int(kBlowUpFactor)) +
                    " times what its fall and its bodies can give): flagged diverged, the fluid "
                    "stops. Lower cfl or dt_max; FluidDef::domain also catches escapes");
      }
      if (m_tick.blewUp ||
          ((stats.flags | m_report.flags) & (kStepNonFinite | kStepEscaped | kStepDtCollapsed))) {
        m_report.last = stats;
        if (m_def.onFluidStep) m_def.onFluidStep(stats);
        m_diverged = true;
        if (m_report.failedAt < 0) m_report.failedAt = m_fluid->time();
        break;
      }
      applyFluidLoads(live, Real(stats.dt));
      guardLeaks(live, stats);
      guardTankWalls(stats);
      m_report.last = stats;
      if (m_def.onFluidStep) m_def.onFluidStep(stats);
      lastStepSeconds = now() - stepStartBudget;
      stepSeconds += lastStepSeconds;
      iterations += stats.solverIterations + stats.viscosityIterations;
    }
    m_window += elapsed;
    FLOTSAM_ASSERT(cap <= 0 || m_tick.fluidSteps <= cap, "a tick never takes more than its cap");
    FLOTSAM_ASSERT(!(elapsed < 0), "the fluid's time never runs back");
    m_tick.fluidAdvanced = elapsed;
    if (!m_diverged && elapsed < tick * (1 - 1e-9)) fallBehind(live, tick, elapsed, cap, wasSlow);

    handBodiesToBullet(live, tick);
  }
  m_times.fluidSeconds += fluidSeconds;
  m_times.couplingSeconds += secondsSince(tickStart) - fluidSeconds;
  measureStepCost(stepSeconds, iterations);
  m_tick.wallSeconds = now() - budgetStart;
  hold.reset();
  if (m_prevPre) m_prevPre(&world, btScalar(tick));
}

void FluidCoupling::postTick(btDynamicsWorld& world, double tick) {
  if (!checkFluid() || !checkWorld()) {
    if (m_prevPost) m_prevPost(&world, btScalar(tick));
    return;
  }
  const auto tickStart = Clock::now();
  if (!m_preTickRan) {
    // Bullet ticked without our pre-tick hook: it was replaced, and the
    // fluid stood still while the bodies moved on.
    ++m_tick.missedTicks;
    ++m_report.missedTicks;
    misuse(MessageKind::MissedTick,
           "Bullet ticked without the coupling's pre-tick callback (setInternalTickCallback was "
           "called after the coupling was made, replacing it): the fluid did not advance this "
           "tick. Install your callbacks before creating the coupling; they are chained",
           "The coupling chained the new callback after its own");
    if (CallbackPeek::pre(world) != &preTickCallback) {
      m_prevPre = CallbackPeek::pre(world);
      installCallbacks();
    }
  }
  m_bodies->whereFresh = false;  // a callback of the game's may have removed objects
  m_preTickRan = false;
  for (Body& b : *m_bodies) {
    if (!b.alive || !b.touched) continue;
    FLOTSAM_ASSERT(!b.set.isNull(), "a body the fluid touched has its samples in the fluid");
    b.touched = false;
    // A callback of the game's chained after ours may have removed it.
    if (!inWorld(b)) continue;
    btRigidBody& rb = *b.body;
    if (rb.isStaticOrKinematicObject() || rb.getInvMass() <= 0) continue;
    // Bullet's solver changed the tick velocity by contacts and constraints.
    // The end velocity is Bullet's result plus what the sub-cycle added on
    // top of the tick's average velocity, less any part of that addition
    // that pushes against the solver's correction: a body resting on the
    // floor would otherwise keep the a·T/2 by which its end velocity exceeds
    // the average, pointing into the floor, tick after tick.
    // In slow motion the sub-cycle covered part of the tick, so its end
    // velocity differs from the tick's average by up to the whole velocity,
    // and a correction at the rounding of Bullet's integration (a relative
    // 1e-7 in float) is no contact: projecting on its arbitrary direction
    // would take a random part of the velocity away.
    const bool slow = m_tick.slowMotion;
    const auto carry = [slow](const Vec3& after, const Vec3& tickVelocity, const Vec3& end) {
      const Vec3 correction = after - tickVelocity;
      Vec3 extra = end - tickVelocity;
      const Real c2 = correction.squaredNorm();
      const Real noise = slow ? Real(1e-4) * (after.norm() + end.norm()) : Real(0);
      if (c2 > noise * noise) {
        const Real against = extra.dot(correction);
        if (against < 0) extra -= (against / c2) * correction;
      }
      return Vec3(after + extra);
    };
    rb.setLinearVelocity(toBullet(carry(fromBullet(rb.getLinearVelocity()), b.vTick, b.v1)));
    // Angular: Bullet's change also holds its implicit gyroscopic term, which
    // acts without any contact; it is carried over whole, as before, which
    // keeps the angular momentum of fluid and body conserved.
    rb.setAngularVelocity(toBullet(b.w1 + (fromBullet(rb.getAngularVelocity()) - b.wTick)));
  }
  m_times.couplingSeconds += secondsSince(tickStart);
  if (m_prevPost) m_prevPost(&world, btScalar(tick));
}

}  // namespace flotsam::coupling
