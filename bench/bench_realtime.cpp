// Real time inside a game loop: a tank of water with five floating crates
// in an ordinary Bullet world, stepped at 60 Hz (one stepSimulation of 1/60 s
// a frame, one tick), with the fluid advancing inside Bullet's ticks under
// DFSPH. Prints the distribution of wall time per frame (median, 95th and
// 99th percentile, max) after a warm-up, for a particle count or, with
// --find-max, for growing counts until the 99th percentile passes the frame
// (16.7 ms). `--scene lake`: the same tank with one crate at rest and
// sleeping (FluidDef::sleep) off and on side by side: wall time per
// simulated second and the awake fraction over time. `--scene boat`: the
// lake with a boat towed across it at 0.5 m/s after the warm-up, sleeping
// off and on: the same, with the boat's draft and the wave height at a
// probe on its path. `--teleport`: a
// kinematic crate set into the water in one frame, as a game teleports one,
// run without a budget and with the one given, side by side: the frame
// times around it and how far the fluid fell behind. See bench/README.md.
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/tank.h>
#include <flotsam/fluid_query.h>

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace {

using flotsam::Aabb;
using flotsam::Real;
using flotsam::Vec3;

constexpr double kFrame = 1.0 / 60;  // s: one Bullet tick per frame
constexpr double kFrameMs = 1000 * kFrame;
constexpr Real kDepth = Real(0.3);   // m of water
constexpr Real kCrate = Real(0.06);  // m, half extent of a crate
constexpr const char* kHeader =
    "particles,radius,threads,max_steps_per_tick,frames,median_ms,p95_ms,p99_ms,max_ms,"
    "mean_fluid_steps,mean_iterations,budget_bound_fraction,avg_density_error,crates,"
    "viscosity_solver,fluid_time_fraction";
constexpr const char* kTeleportHeader =
    "scene,particles,radius,threads,max_steps_per_tick,budget_ms,frames,median_ms,p99_ms,max_ms,"
    "max_fluid_steps,slow_frames,fluid_behind_s,diverged,stopped";
constexpr const char* kLakeHeader =
    "scene,sleep,particles,radius,threads,warmup_frames,frames,wall_s_per_sim_s,median_ms,"
    "p99_ms,mean_awake_fraction,final_awake_fraction,crate_y_mean_m,avg_density_error,"
    "boat_draft_m,wave_height_m";
// The boat: a 0.4 x 0.12 x 0.2 m box of 500 kg/m³ (a 6 cm draft), towed
// along x at kBoatSpeed (its other velocities held at zero but the heave).
constexpr Real kBoatHalfX = Real(0.2), kBoatHalfY = Real(0.06), kBoatHalfZ = Real(0.1);
constexpr double kBoatSpeed = 0.5;  // m/s

struct Options {
  double radius = 0.018;  ///< m
  int particles = 10000;  ///< target count
  int threads = 2;
  int frames = 600;       ///< measured frames (10 s)
  int warmup = 60;        ///< frames before measuring (crates settling)
  int maxSteps = 0;       ///< CouplingDef::maxStepsPerTick
  int maxIterations = 0;  ///< CouplingDef::budgetMaxIterations
  bool findMax = false;
  /// Crates: 0 for the default five (300–900 kg/m³), else N crates of
  /// 200 to 2000 kg/m³, log-spaced (some float, some sink).
  int crates = 0;
  std::string viscositySolver = "explicit";  ///< FluidDef::viscositySolver
  bool lake = false;                         ///< --scene lake: one crate, sleeping off and on
  bool boat = false;                         ///< --scene boat: the lake and a towed boat
  int sleep = -1;          ///< --sleep 0/1: that one only; -1: both (lake) or off (tank)
  double budgetMs = 0;     ///< CouplingDef::tickBudgetSeconds, ms
  bool teleport = false;   ///< --teleport: a kinematic crate set into the water
  double stopAfter = 60;   ///< s of wall time after which a run stops (a runaway)
  double dtMax = 0;        ///< FluidDef::dtMax, s; 0: its default
  double viscosity = -1;   ///< FluidDef::viscosity, m²/s; < 0: its default
  double artificial = -1;  ///< FluidDef::artificialViscosity; < 0: its default
};

struct Result {
  int particles = 0;
  double median = 0, p95 = 0, p99 = 0, max = 0;  // ms
  double meanSteps = 0, boundFraction = 0, densityError = 0, iterations = 0;
  double wallPerSim = 0;                             // s of wall time per simulated s
  double meanAwake = 0, finalAwake = 0, crateY = 0;  // lake: fractions, m
  double fluidFraction = 0;     // the fluid's time over Bullet's (1: real time, < 1: slow motion)
  std::vector<double> crateYs;  // m, each crate's mean height
  double boatDraft = 0;         // m, mean over the towed frames
  double waveHeight = 0;        // m, the probe's highest water over its level at rest
  int maxSteps = 0, slowFrames = 0;  // teleport
  double behind = 0;                 // s the fluid fell behind Bullet
  double lowestY = 0;                // m, the lowest particle at the end (the floor is at 0)
  std::size_t belowFloor = 0;        // particles under the tank's floor at the end
  bool diverged = false, stopped = false;
};

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const std::size_t k = std::min(v.size() - 1, std::size_t(std::ceil(q * double(v.size())) - 1));
  return v[k];
}

Result run(const Options& o, int target, bool sleep) {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, btScalar(-9.81), 0));

  // A square tank whose water holds `target` particles at spacing 2r.
  const double d = 2 * o.radius;
  const double layers = std::floor(double(kDepth) / d);
  const double side = std::max(0.3, std::round(std::sqrt(double(target) / layers)) * d);
  const Aabb box{Vec3::Zero(), Vec3(Real(side), Real(2 * kDepth), Real(side))};

  btBoxShape crateShape(btVector3(kCrate, kCrate, kCrate));
  std::vector<std::unique_ptr<btRigidBody>> crates;
  std::vector<double> density = {300, 450, 600, 750, 900};
  if (o.lake) {
    density = {500};  // the lake: one half-dense crate in the middle, at rest at its draft
  } else if (o.crates > 0) {
    density.clear();
    for (int i = 0; i < o.crates; ++i)
      density.push_back(200 * std::pow(10.0, o.crates > 1 ? double(i) / (o.crates - 1) : 0.0));
  }
  // The teleport's crate: kinematic, held above the tank until it is set
  // into the water, near the floor, in one frame.
  std::unique_ptr<btRigidBody> jumper;
  if (o.teleport) {
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, &crateShape);
    info.m_startWorldTransform.setOrigin(
        btVector3(btScalar(side / 2), btScalar(3 * kDepth), btScalar(side / 2)));
    jumper = std::make_unique<btRigidBody>(info);
    jumper->setCollisionFlags(jumper->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    jumper->setActivationState(DISABLE_DEACTIVATION);
    world.addRigidBody(jumper.get());
  }
  const int count = int(density.size());
  for (int i = 0; i < count; ++i) {
    const btScalar mass = btScalar(density[i] * 8 * double(kCrate * kCrate * kCrate));
    btVector3 inertia;
    crateShape.calculateLocalInertia(mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, &crateShape, inertia);
    const double x =
        o.lake ? side / 2 : side * (0.2 + 0.6 * (count > 1 ? double(i) / (count - 1) : 0.5));
    const double z = o.lake ? side / 2 : side * (i % 2 ? 0.35 : 0.65);
    // The lake's crate starts at its draft (half submerged), so that the
    // water is at rest from the start.
    const double y = o.lake ? double(kDepth) : double(kDepth + kCrate);
    info.m_startWorldTransform.setOrigin(btVector3(btScalar(x), btScalar(y), btScalar(z)));
    crates.push_back(std::make_unique<btRigidBody>(info));
    world.addRigidBody(crates.back().get());
  }

  // The boat: floating at its draft at a quarter of the lake's width, from
  // a tenth of its length, towed after the warm-up.
  btBoxShape boatShape(btVector3(kBoatHalfX, kBoatHalfY, kBoatHalfZ));
  std::unique_ptr<btRigidBody> boat;
  const double boatZ = side / 4, boatStartX = 0.1 * side + double(kBoatHalfX);
  if (o.boat) {
    const btScalar mass = btScalar(500 * 8 * double(kBoatHalfX * kBoatHalfY * kBoatHalfZ));
    btVector3 inertia;
    boatShape.calculateLocalInertia(mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, &boatShape, inertia);
    info.m_startWorldTransform.setOrigin(
        btVector3(btScalar(boatStartX), btScalar(kDepth), btScalar(boatZ)));
    boat = std::make_unique<btRigidBody>(info);
    boat->setActivationState(DISABLE_DEACTIVATION);
    world.addRigidBody(boat.get());
  }

  flotsam::FluidDef def;
  def.particleRadius = Real(o.radius);
  def.viscositySolver = o.viscositySolver;
  def.sleep = sleep;
  if (o.dtMax > 0) def.dtMax = Real(o.dtMax);
  if (o.viscosity >= 0) def.viscosity = Real(o.viscosity);
  if (o.artificial >= 0) def.artificialViscosity = Real(o.artificial);
  auto madeFluid = flotsam::FluidWorld::create(def);
  flotsam::coupling::CouplingDef cdef;
  cdef.threads = o.threads;
  cdef.maxStepsPerTick = o.maxSteps;
  cdef.budgetMaxIterations = o.maxIterations;
  cdef.tickBudgetSeconds = o.budgetMs / 1000;
  Result r;
  if (!madeFluid) {
    std::fprintf(stderr, "bench_realtime: %s\n", madeFluid.error().c_str());
    return r;
  }
  const std::unique_ptr<flotsam::FluidWorld> fluid = std::move(*madeFluid);
  auto madeCoupling = flotsam::coupling::FluidCoupling::create(world, *fluid, cdef);
  if (!madeCoupling) {
    std::fprintf(stderr, "bench_realtime: %s\n", madeCoupling.error().c_str());
    return r;
  }
  const std::unique_ptr<flotsam::coupling::FluidCoupling> coupling = std::move(*madeCoupling);
  for (auto& crate : crates) (void)coupling->addBody(*crate);
  if (jumper) (void)coupling->addBody(*jumper);
  if (boat) (void)coupling->addBody(*boat);
  flotsam::coupling::TankDef tank;
  tank.box = box;
  tank.fillDepth = kDepth;
  tank.wallThickness = Real(0.2);
  const auto made = flotsam::coupling::makeTank(*coupling, tank);
  if (!made) {
    std::fprintf(stderr, "bench_realtime: %s\n", made.error().c_str());
    return r;
  }
  r.particles = int(made->particles);

  std::vector<double> ms;
  ms.reserve(std::size_t(o.frames));
  double steps = 0, bound = 0, err = 0, iters = 0, awake = 0, crateY = 0, advanced = 0;
  r.crateYs.assign(crates.size(), 0);
  const double particles = double(std::max<std::size_t>(1, made->particles));
  // The boat's probe: on its path, half way along it; the level at rest is
  // the one at the end of the warm-up.
  const Vec3 probe(Real(side / 2), 0, Real(boatZ));
  double restLevel = 0, draft = 0;
  int towed = 0;
  const auto runStart = std::chrono::steady_clock::now();
  for (int f = 0; f < o.warmup + o.frames && !coupling->diverged(); ++f) {
    if (boat && f >= o.warmup) {
      const btVector3 v = boat->getLinearVelocity();
      boat->setLinearVelocity(btVector3(btScalar(kBoatSpeed), v.y(), 0));
      boat->setAngularVelocity(btVector3(0, 0, 0));
    }
    if (jumper && f == o.warmup) {
      btTransform into = jumper->getWorldTransform();
      into.setOrigin(btVector3(btScalar(side / 2), btScalar(1.2 * kCrate), btScalar(side / 2)));
      jumper->setWorldTransform(into);
    }
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - runStart).count() >
        o.stopAfter) {
      r.stopped = true;  // a runaway: the frames so far tell it
      break;
    }
    const auto t0 = std::chrono::steady_clock::now();
    world.stepSimulation(btScalar(kFrame), 1, btScalar(kFrame));
    const double wall =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const double awakeNow = double(coupling->lastTick().awakeParticles) / particles;
    // The awake fraction over time, every half second, warm-up included.
    if (o.lake && (f + 1) % 30 == 0)
      std::fprintf(stderr, "# sleep %d t %.1f s awake_fraction %.4f frame_ms %.1f\n", sleep ? 1 : 0,
                   double(f + 1) * kFrame, awakeNow, wall);
    if (boat && (f + 1 == o.warmup || (f >= o.warmup && f % 6 == 0))) {
      // The probe, outside the frame's timing: the water's top there.
      const flotsam::FluidQuery query(*fluid);
      const std::optional<Real> top = query.waterTop(probe);
      if (f + 1 == o.warmup) restLevel = top ? double(*top) : 0;
      if (f >= o.warmup && top) r.waveHeight = std::max(r.waveHeight, double(*top) - restLevel);
    }
    if (boat && f >= o.warmup) {
      // The draft: how deep the boat's bottom lies under the level at rest.
      draft += restLevel - (double(boat->getCenterOfMassPosition().y()) - double(kBoatHalfY));
      ++towed;
    }
    if (f < o.warmup) continue;
    awake += awakeNow;
    r.finalAwake = awakeNow;
    crateY += double(crates[0]->getCenterOfMassPosition().y());
    for (std::size_t c = 0; c < crates.size(); ++c)
      r.crateYs[c] += double(crates[c]->getCenterOfMassPosition().y());
    ms.push_back(wall);
    const flotsam::coupling::TickStats& t = coupling->lastTick();
    steps += t.fluidSteps;
    advanced += t.fluidAdvanced;
    r.maxSteps = std::max(r.maxSteps, t.fluidSteps);
    r.slowFrames += t.slowMotion ? 1 : 0;
    r.behind = t.fluidBehind;
    iters += t.solverIterations;
    bound += t.budgetBound ? 1 : 0;
    err += coupling->takeReport().last.avgDensityError;
  }
  r.diverged = coupling->diverged();
  // Water that passed through the tank's floor (a leak) and falls on.
  r.lowestY = std::numeric_limits<double>::infinity();
  for (const Vec3& x : fluid->positions()) {
    r.lowestY = std::min(r.lowestY, double(x.y()));
    r.belowFloor += x.y() < box.lo.y() ? 1 : 0;
  }
  if (r.diverged) std::fprintf(stderr, "bench_realtime: the fluid diverged\n");
  for (auto& crate : crates) world.removeRigidBody(crate.get());
  if (jumper) world.removeRigidBody(jumper.get());
  if (boat) world.removeRigidBody(boat.get());
  r.boatDraft = towed > 0 ? draft / towed : 0;
  if (ms.empty()) return r;
  const double n = double(ms.size());
  r.median = percentile(ms, 0.5);
  r.p95 = percentile(ms, 0.95);
  r.p99 = percentile(ms, 0.99);
  r.max = *std::max_element(ms.begin(), ms.end());
  r.meanSteps = steps / n;
  r.iterations = iters / n;
  r.boundFraction = bound / n;
  r.densityError = err / n;
  double total = 0;
  for (double m : ms) total += m;
  r.wallPerSim = total / 1000 / (n * kFrame);
  r.meanAwake = awake / n;
  r.crateY = crateY / n;
  r.fluidFraction = advanced / (n * kFrame);
  for (double& y : r.crateYs) y /= n;
  return r;
}

void print(const Options& o, const Result& r) {
  std::printf("%d,%g,%d,%d,%d,%.2f,%.2f,%.2f,%.2f,%.2f,%.1f,%.2f,%.5f,%d,%s,%.3f\n", r.particles,
              o.radius, o.threads, o.maxSteps, o.frames, r.median, r.p95, r.p99, r.max, r.meanSteps,
              r.iterations, r.boundFraction, r.densityError, o.crates > 0 ? o.crates : 5,
              o.viscositySolver.c_str(), r.fluidFraction);
  // Each crate's mean height, m, to compare runs (a comment line).
  std::fprintf(stderr, "# crate_y_m");
  for (double y : r.crateYs) std::fprintf(stderr, " %.4f", y);
  std::fprintf(stderr, "\n# awake_fraction mean %.3f last %.3f\n", r.meanAwake, r.finalAwake);
  std::fprintf(stderr, "# lowest_particle_y_m %.4f below_floor %zu\n", r.lowestY, r.belowFloor);
  std::fflush(stdout);
}

void printTeleport(const Options& o, const Result& r) {
  std::printf("teleport,%d,%g,%d,%d,%g,%d,%.2f,%.2f,%.2f,%d,%d,%.4f,%d,%d\n", r.particles, o.radius,
              o.threads, o.maxSteps, o.budgetMs, o.frames, r.median, r.p99, r.max, r.maxSteps,
              r.slowFrames, r.behind, r.diverged ? 1 : 0, r.stopped ? 1 : 0);
  std::fflush(stdout);
}

void printLake(const Options& o, bool sleep, const Result& r) {
  std::printf("%s,%d,%d,%g,%d,%d,%d,%.4f,%.2f,%.2f,%.4f,%.4f,%.5f,%.5f,%.5f,%.5f\n",
              o.boat ? "boat" : "lake", sleep ? 1 : 0, r.particles, o.radius, o.threads, o.warmup,
              o.frames, r.wallPerSim, r.median, r.p99, r.meanAwake, r.finalAwake, r.crateY,
              r.densityError, r.boatDraft, r.waveHeight);
  std::fflush(stdout);
}

template <class T>
bool parse(std::string_view text, T& out) {
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && ptr == text.data() + text.size();
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const bool hasValue = i + 1 < argc;
    bool ok = true;
    if (a == "--find-max") {
      o.findMax = true;
    } else if (a == "--scene" && hasValue) {
      const std::string_view scene = argv[++i];
      ok = scene == "lake" || scene == "tank" || scene == "boat";
      o.lake = scene == "lake" || scene == "boat";
      o.boat = scene == "boat";
    } else if (a == "--sleep" && hasValue) {
      ok = parse(argv[++i], o.sleep) && (o.sleep == 0 || o.sleep == 1);
    } else if (a == "--radius" && hasValue) {
      ok = parse(argv[++i], o.radius) && o.radius > 0.004 && o.radius < 0.1;
    } else if (a == "--particles" && hasValue) {
      ok = parse(argv[++i], o.particles) && o.particles >= 100 && o.particles <= 2000000;
    } else if (a == "--threads" && hasValue) {
      ok = parse(argv[++i], o.threads) && o.threads >= 1 && o.threads <= 256;
    } else if (a == "--frames" && hasValue) {
      ok = parse(argv[++i], o.frames) && o.frames >= 1 && o.frames <= 1000000;
    } else if (a == "--warmup" && hasValue) {
      ok = parse(argv[++i], o.warmup) && o.warmup >= 0 && o.warmup <= 1000000;
    } else if (a == "--max-iterations" && hasValue) {
      ok = parse(argv[++i], o.maxIterations) && o.maxIterations >= 0 && o.maxIterations <= 1000;
    } else if (a == "--crates" && hasValue) {
      ok = parse(argv[++i], o.crates) && o.crates >= 1 && o.crates <= 16;
    } else if (a == "--viscosity-solver" && hasValue) {
      o.viscositySolver = argv[++i];
      ok = o.viscositySolver == "explicit" || o.viscositySolver == "implicit";
    } else if (a == "--teleport") {
      o.teleport = true;
    } else if (a == "--budget-ms" && hasValue) {
      ok = parse(argv[++i], o.budgetMs) && o.budgetMs >= 0 && o.budgetMs <= 10000;
    } else if (a == "--stop-after" && hasValue) {
      ok = parse(argv[++i], o.stopAfter) && o.stopAfter > 0 && o.stopAfter <= 86400;
    } else if (a == "--dt-max" && hasValue) {
      ok = parse(argv[++i], o.dtMax) && o.dtMax > 0 && o.dtMax <= 1;
    } else if (a == "--viscosity" && hasValue) {
      ok = parse(argv[++i], o.viscosity) && o.viscosity >= 0 && o.viscosity <= 1000;
    } else if (a == "--artificial-viscosity" && hasValue) {
      ok = parse(argv[++i], o.artificial) && o.artificial >= 0 && o.artificial <= 10;
    } else if (a == "--max-steps" && hasValue) {
      ok = parse(argv[++i], o.maxSteps) && o.maxSteps >= 0 && o.maxSteps <= 1000;
    } else {
      ok = false;
    }
    if (!ok) {
      std::fprintf(
          stderr,
          "usage: bench_realtime [--particles N] [--radius R] [--threads T] [--frames F]"
          " [--warmup W] [--max-steps S] [--max-iterations I] [--crates N]"
          " [--viscosity-solver explicit|implicit] [--find-max] [--scene tank|lake|boat] [--sleep "
          "0|1]"
          " [--teleport] [--budget-ms B] [--stop-after S] [--dt-max S] [--viscosity NU]"
          " [--artificial-viscosity A]\n"
          "  --particles N  water particles, 100..2e6 (default 10000)\n"
          "  --radius R     particle radius, m, 0.004..0.1 (default 0.018)\n"
          "  --threads T    threads of the fluid's pool (default 2)\n"
          "  --frames F     measured 60 Hz frames (default 600)\n"
          "  --warmup W     frames before measuring (default 60)\n"
          "  --max-steps S  CouplingDef::maxStepsPerTick, 0: no budget (default 0)\n"
          "  --max-iterations I  CouplingDef::budgetMaxIterations (default 0)\n"
          "  --crates N     N crates of 200..2000 kg/m³, 1..16 (default: five of 300..900)\n"
          "  --viscosity-solver V  explicit or implicit (default explicit)\n"
          "  --find-max     from N up by 25%% until the 99th percentile passes 16.7 ms\n"
          "  --scene S      tank (crates, default), lake (one crate at rest,\n"
          "                 sleeping off and on side by side) or boat (the lake\n"
          "                 and a boat towed across it after the warm-up)\n"
          "  --sleep B      FluidDef::sleep, 0 or 1 (default: tank 0, lake both)\n"
          "  --budget-ms B  CouplingDef::tickBudgetSeconds, ms, 0: none (default 0)\n"
          "  --teleport     a kinematic crate set into the water at the first measured\n"
          "                 frame; one row without a budget, one with the one given\n"
          "  --stop-after S a run stops after S s of wall time (default 60)\n"
          "  --dt-max S     FluidDef::dtMax, s, 0..1 (default the library's, 0.005):\n"
          "                 1/60 lets a calm tank take one step a frame\n"
          "  --viscosity NU FluidDef::viscosity, m²/s (default the library's)\n"
          "  --artificial-viscosity A  FluidDef::artificialViscosity (default the\n"
          "                 library's)\n");
      return 2;
    }
  }
  if (o.lake) {
    std::printf("%s\n", kLakeHeader);
    for (int sleep = 0; sleep <= 1; ++sleep) {
      if (o.sleep >= 0 && sleep != o.sleep) continue;
      const Result r = run(o, o.particles, sleep == 1);
      if (r.particles == 0) return 1;
      printLake(o, sleep == 1, r);
    }
    return 0;
  }
  const bool sleep = o.sleep == 1;
  if (o.teleport) {
    std::printf("%s\n", kTeleportHeader);
    Options none = o;
    none.maxSteps = 0;
    none.budgetMs = 0;
    for (const Options& each : {none, o}) {
      const Result r = run(each, each.particles, sleep);
      if (r.particles == 0) return 1;
      printTeleport(each, r);
      if (o.maxSteps == 0 && o.budgetMs == 0) break;  // no budget given: the one row
    }
    return 0;
  }
  std::printf("%s\n", kHeader);
  if (!o.findMax) {
    const Result r = run(o, o.particles, sleep);
    if (r.particles == 0) return 1;
    print(o, r);
    return 0;
  }
  int largest = 0;
  for (int target = o.particles; target <= 2000000; target = target * 5 / 4) {
    const Result r = run(o, target, sleep);
    if (r.particles == 0) return 1;
    print(o, r);
    if (r.p99 > kFrameMs) break;
    largest = r.particles;
  }
  std::printf("# largest particle count with p99 <= %.1f ms at %d threads: %d\n", kFrameMs,
              o.threads, largest);
  return 0;
}
