// The top level, `simulation`, `fluid` and `container` of a scene file, and
// the checks that span them (blocks inside the container, an empty scene,
// sizes the core cannot hold). Bodies are read in body_reader.cpp, probes
// in probe_reader.cpp.

#include "scene/scene_reader.h"

#include "scene/scene_keys.h"
#include "scene/scene_limits.h"
#include "scene/scene_meshes.h"

#include <flotsam/coupling/coupling_settings.h>
#include <flotsam/fluid_world.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdio>
#include <map>

namespace flotsam::cli {

namespace {

// A fluid block may touch the container's walls; this absorbs the rounding of
// numbers written in decimal (0.1 + 0.2).
constexpr double kContainerTolerance = 1e-9;

constexpr const char* kAxisNames[3] = {"x", "y", "z"};

std::string joinNames(std::span<const std::string_view> names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += i + 1 == names.size() ? " or " : ", ";
    out += names[i];
  }
  return out;
}

// "min must be < max on every axis: y 0.5 >= 0.2"; empty when it is.
std::string boxOrderProblem(const SceneVec& lo, const SceneVec& hi) {
  std::string axes;
  for (int a = 0; a < 3; ++a)
    if (!(lo[a] < hi[a])) {
      if (!axes.empty()) axes += ", ";
      axes += std::string(kAxisNames[a]) + " " + numberText(lo[a]) + " >= " + numberText(hi[a]);
    }
  return axes.empty() ? std::string() : "min must be < max on every axis, got " + axes;
}

void readName(const ObjectReader& top, Scene& scene) {
  const auto name = top.string("name");
  if (!name) return;
  const bool dots = *name == "." || *name == "..";
  bool bad = name->empty() || dots;
  for (char c : *name)
    bad = bad || c == '/' || c == '\\' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
  if (bad) {
    top.diag().error("name",
                     "must be usable as a folder name (not empty, \".\" or \"..\", no \"/\", "
                     "\"\\\" or control characters), got " +
                         quoteText(*name));
    return;
  }
  scene.name = *name;
}

// Reads `key`, a name out of `names` (a registry of the core's), into `out`;
// otherwise one line: "unknown WHAT \"x\" (available: a or b)".
void readName(const ObjectReader& r, Diagnostics& diag, const char* key, const char* what,
              std::span<const std::string_view> names, std::string& out) {
  const auto name = r.string(key);
  if (!name) return;
  if (std::any_of(names.begin(), names.end(), [&](std::string_view n) { return n == *name; }))
    out = *name;
  else
    diag.error(r.pathOf(key), std::string("unknown ") + what + " " + quoteText(*name) +
                                  " (available: " + joinNames(names) + ")");
}

void readSimulation(const Json& object, Diagnostics& diag, SimulationSettings& sim,
                    bool& radiusOk) {
  checkKnownKeys(object, "simulation", keys::kSimulation, diag);
  const ObjectReader r(object, "simulation", diag);

  const auto radius = r.positive("particle_radius", "m", /*required=*/true);
  radiusOk = radius.has_value();
  if (radius) sim.particleRadius = *radius;

  if (const auto kernel = r.string("kernel")) {
    if (const auto type = kernelFromName(*kernel))
      sim.kernel = *type;
    else
      diag.error(r.pathOf("kernel"),
                 "unknown kernel " + quoteText(*kernel) + " (expected cubic or wendland)");
  }

  readName(r, diag, "solver", "solver", pressureSolverNames(), sim.solver);

  if (const auto coupling = r.string("coupling")) {
    if (*coupling == "strong" || *coupling == "weak")
      sim.strongCoupling = *coupling == "strong";
    else
      diag.error(r.pathOf("coupling"),
                 "unknown coupling " + quoteText(*coupling) + " (expected strong or weak)");
  }

  if (const auto v = r.nonNegative("added_mass", "")) {
    if (*v > coupling::kMaxAddedMass)
      diag.error(r.pathOf("added_mass"), "must be at most " + numberText(coupling::kMaxAddedMass) +
                                             ", got " + numberText(*v));
    else
      sim.addedMass = *v;
  }

  if (const Json* k = r.find("stiffness"); k && !k->is_null())
    sim.stiffness = r.positive("stiffness", "m²/s²");
  if (const auto v = r.positive("max_density_error", "")) sim.maxDensityError = *v;
  if (const auto v = r.positive("max_divergence_error", "")) sim.maxDivergenceError = *v;
  if (const auto v = r.integer("max_iterations", 1, INT_MAX)) sim.maxIterations = *v;
  if (const auto v = r.positive("cfl", "")) sim.cfl = *v;
  if (const auto v = r.positive("dt_max", "s")) sim.dtMax = *v;
  if (const Json* f = r.find("fixed_dt"); f && !f->is_null()) {
    if (f->is_number() && !(f->get<double>() > 0))
      diag.error(r.pathOf("fixed_dt"), "must be > 0 s (or null for the adaptive step), got " +
                                           numberText(f->get<double>()));
    else
      sim.fixedDt = r.positive("fixed_dt", "s");
  }
  if (const auto v = r.vec3("gravity")) sim.gravity = *v;
  if (const auto v = r.boolean("sleep")) sim.sleep = *v;

  const auto duration = r.positive("duration", "s", /*required=*/true);
  if (duration) sim.duration = *duration;
  const auto fps = r.positive("output_fps", "frames/s");
  if (fps) sim.outputFps = *fps;
  if (duration && (fps || !r.has("output_fps"))) {
    const double frames = sim.duration * sim.outputFps + 1;
    if (!(frames <= kMaxOutputFrames))
      diag.error(r.pathOf("output_fps"),
                 "duration × output_fps asks for " + numberText(std::floor(frames)) +
                     " output frames, more than " + numberText(kMaxOutputFrames));
  }
}

// Reads one box with `min` and `max`; false when either is missing or wrong.
bool readBox(const Json& object, const std::string& path, std::span<const std::string_view> known,
             Diagnostics& diag, SceneVec& lo, SceneVec& hi) {
  checkKnownKeys(object, path, known, diag);
  const ObjectReader r(object, path, diag);
  const auto mn = r.vec3("min", true);
  const auto mx = r.vec3("max", true);
  if (!mn || !mx) return false;
  lo = *mn;
  hi = *mx;
  if (const std::string problem = boxOrderProblem(lo, hi); !problem.empty()) {
    diag.error(path, problem);
    return false;
  }
  return true;
}

bool readSources(const ObjectReader& r, Diagnostics& diag, FluidSettings& fluid);

// Reads `fluid.air_drag`: true, false or an object of the air's settings.
void readAirDrag(const ObjectReader& fluidReader, Diagnostics& diag, FluidSettings& fluid) {
  const Json* value = fluidReader.find("air_drag");
  if (!value) return;
  const std::string path = fluidReader.pathOf("air_drag");
  if (value->is_boolean()) {
    if (value->get<bool>()) fluid.airDrag = AirDragSettings{};
    return;
  }
  if (!value->is_object()) {
    diag.error(path,
               "expected true, false or an object of the air's settings, got " + describe(*value));
    return;
  }
  checkKnownKeys(*value, path, keys::kAirDrag, diag);
  const ObjectReader r(*value, path, diag);
  AirDragSettings air;
  if (const auto v = r.positive("air_density", "kg/m³")) air.airDensity = *v;
  if (const auto v = r.positive("air_viscosity", "Pa·s")) air.airViscosity = *v;
  if (const auto v = r.vec3("wind")) air.wind = *v;
  if (const auto v = r.positive("liquid_surface_tension", "N/m")) air.liquidSurfaceTension = *v;
  if (const auto v = r.positive("liquid_viscosity", "Pa·s")) air.liquidViscosity = *v;
  fluid.airDrag = air;
}

// Reads `fluid.vorticity`: true, false or an object of the model's settings.
void readVorticity(const ObjectReader& fluidReader, Diagnostics& diag, FluidSettings& fluid) {
  const Json* value = fluidReader.find("vorticity");
  if (!value) return;
  const std::string path = fluidReader.pathOf("vorticity");
  if (value->is_boolean()) {
    if (value->get<bool>()) fluid.vorticity = VorticitySettings{};
    return;
  }
  if (!value->is_object()) {
    diag.error(path, "expected true, false or an object of the vorticity model's settings, got " +
                         describe(*value));
    return;
  }
  checkKnownKeys(*value, path, keys::kVorticity, diag);
  const ObjectReader r(*value, path, diag);
  VorticitySettings vort;
  if (const auto v = r.positive("coefficient", "m²/s")) vort.coefficient = *v;
  if (const auto v = r.positive("inertia", "m²")) vort.inertia = *v;
  if (const auto v = r.nonNegative("angular_viscosity", "m²/s")) vort.angularViscosity = *v;
  fluid.vorticity = vort;
}

// Reads `fluid`; `blocksOk` tells whether every block was read.
void readFluid(const Json& object, Diagnostics& diag, FluidSettings& fluid, bool& blocksOk,
               bool& sourcesOk) {
  checkKnownKeys(object, "fluid", keys::kFluid, diag);
  const ObjectReader r(object, "fluid", diag);
  if (const auto v = r.positive("rest_density", "kg/m³")) fluid.restDensity = *v;
  if (const auto v = r.nonNegative("viscosity", "m²/s")) fluid.viscosity = *v;
  if (const auto v = r.nonNegative("boundary_viscosity", "m²/s")) fluid.boundaryViscosity = *v;
  if (const auto v = r.nonNegative("surface_tension", "")) fluid.surfaceTension = *v;
  if (const auto v = r.nonNegative("artificial_viscosity", "")) {
    if (*v > kMaxArtificialViscosity)
      diag.error(
          r.pathOf("artificial_viscosity"),
          "must be at most " + numberText(kMaxArtificialViscosity) + ", got " + numberText(*v));
    else
      fluid.artificialViscosity = *v;
  }
  readName(r, diag, "viscosity_solver", "viscosity solver", viscositySolverNames(),
           fluid.viscositySolver);
  readName(r, diag, "surface_tension_model", "surface tension model", surfaceTensionModelNames(),
           fluid.surfaceTensionModel);
  readAirDrag(r, diag, fluid);
  readVorticity(r, diag, fluid);
  sourcesOk = readSources(r, diag, fluid);
  blocksOk = true;
  const Json* blocks = r.array("blocks");
  if (!blocks) {
    blocksOk = !r.has("blocks");
    return;
  }
  for (std::size_t i = 0; i < blocks->size(); ++i) {
    const std::string path = indexPath("fluid.blocks", i);
    const Json& b = (*blocks)[i];
    if (!b.is_object()) {
      diag.error(path, "expected an object with min and max, got " + describe(b));
      blocksOk = false;
      continue;
    }
    FluidBlock block;
    if (readBox(b, path, keys::kBlock, diag, block.min, block.max))
      fluid.blocks.push_back(block);
    else
      blocksOk = false;
  }
}

// Reads one emitter; false when something in it is wrong.
bool readEmitter(const Json& object, const std::string& path, Diagnostics& diag,
                 EmitterSettings& e) {
  checkKnownKeys(object, path, keys::kEmitter, diag);
  const ObjectReader r(object, path, diag);
  const std::size_t before = diag.count();
  if (const auto c = r.vec3("center", true)) e.center = *c;
  if (const auto n = r.vec3("normal", true)) {
    if (n->squaredNorm() > 0 && std::isfinite(n->squaredNorm()))
      e.normal = *n;
    else
      diag.error(r.pathOf("normal"), "must be a non-zero vector, got [" + numberText(n->x()) +
                                         ", " + numberText(n->y()) + ", " + numberText(n->z()) +
                                         "]");
  }
  const bool disc = r.has("radius"), rect = r.has("size");
  if (disc == rect) {
    diag.error(path, disc ? "give radius (a disc) or size (a rectangle), not both"
                          : "missing radius (a disc) or size [w, h] (a rectangle)");
  } else if (disc) {
    if (const auto v = r.positive("radius", "m")) e.radius = *v;
  } else {
    e.rectangle = true;
    const Json& size = *r.find("size");
    if (!size.is_array() || size.size() != 2) {
      diag.error(r.pathOf("size"), "expected [width, height] in m, got " + describe(size));
    } else {
      for (std::size_t k = 0; k < 2; ++k) {
        const std::string at = indexPath(r.pathOf("size"), k);
        if (const auto v = readNumber(size[k], at, diag)) {
          if (*v > 0)
            (k == 0 ? e.width : e.height) = *v;
          else
            diag.error(at, "must be > 0 m, got " + numberText(*v));
        }
      }
    }
  }
  if (const auto v = r.positive("speed", "m/s", true)) e.speed = *v;
  if (const auto v = r.nonNegative("start", "s")) e.start = *v;
  if (const auto v = r.nonNegative("stop", "s")) {
    if (*v < e.start)
      diag.error(r.pathOf("stop"),
                 "must be >= start (" + numberText(e.start) + " s), got " + numberText(*v));
    else
      e.stop = *v;
  }
  return diag.count() == before;
}

// Reads `fluid.emitters` and `fluid.drains`; false when one is wrong.
bool readSources(const ObjectReader& r, Diagnostics& diag, FluidSettings& fluid) {
  bool ok = true;
  if (const Json* list = r.array("emitters")) {
    for (std::size_t i = 0; i < list->size(); ++i) {
      const std::string path = indexPath("fluid.emitters", i);
      const Json& e = (*list)[i];
      EmitterSettings emitter;
      if (!e.is_object()) {
        diag.error(path, "expected an object with center, normal, radius or size, and speed, got " +
                             describe(e));
        ok = false;
      } else if (readEmitter(e, path, diag, emitter)) {
        fluid.emitters.push_back(emitter);
      } else {
        ok = false;
      }
    }
  } else if (r.has("emitters")) {
    ok = false;
  }
  if (const Json* list = r.array("drains")) {
    for (std::size_t i = 0; i < list->size(); ++i) {
      const std::string path = indexPath("fluid.drains", i);
      const Json& d = (*list)[i];
      DrainSettings drain;
      if (!d.is_object()) {
        diag.error(path, "expected an object with min and max, got " + describe(d));
        ok = false;
      } else if (readBox(d, path, keys::kDrain, diag, drain.min, drain.max)) {
        fluid.drains.push_back(drain);
      } else {
        ok = false;
      }
    }
  } else if (r.has("drains")) {
    ok = false;
  }
  return ok;
}

std::optional<ContainerSettings> readContainer(const Json& object, Diagnostics& diag) {
  ContainerSettings c;
  const ObjectReader r(object, "container", diag);
  const bool boxOk = readBox(object, "container", keys::kContainer, diag, c.min, c.max);
  if (const auto v = r.boolean("open_top")) c.openTop = *v;
  if (const auto v = r.nonNegative("adhesion", "m⁴/(kg·s²)")) c.adhesion = *v;
  if (!boxOk) return std::nullopt;
  return c;
}

// Blocks that reach outside the container (within kContainerTolerance).
void checkBlocksInContainer(const Scene& scene, Diagnostics& diag) {
  const ContainerSettings& c = *scene.container;
  for (std::size_t i = 0; i < scene.fluid.blocks.size(); ++i) {
    const FluidBlock& b = scene.fluid.blocks[i];
    std::string out;
    for (int a = 0; a < 3; ++a) {
      const auto add = [&](const char* end, double v, const char* rel, double bound) {
        if (!out.empty()) out += ", ";
        out += std::string(end) + "." + kAxisNames[a] + " = " + numberText(v) + " " + rel +
               " container." + end + "." + kAxisNames[a] + " = " + numberText(bound);
      };
      if (b.min[a] < c.min[a] - kContainerTolerance) add("min", b.min[a], "<", c.min[a]);
      if (b.max[a] > c.max[a] + kContainerTolerance) add("max", b.max[a], ">", c.max[a]);
    }
    if (!out.empty())
      diag.error(indexPath("fluid.blocks", i), "lies outside the container: " + out);
  }
}

// An empty scene, and scenes larger than the core can index.
// Called with at least one block, all valid, and a valid radius.
void checkParticleCounts(const Scene& scene, Diagnostics& diag) {
  const double r = scene.simulation.particleRadius;
  double total = 0;
  for (const FluidBlock& b : scene.fluid.blocks) {
    // The lattice count saturates at 2⁶⁴; past what a double counts exactly
    // the block's volume over (2r)³ says how many instead.
    const double lattice = double(blockLatticeCount(b, r));
    const SceneVec size = b.max - b.min;
    total += lattice < 0x1p53 ? lattice : size.x() * size.y() * size.z() / std::pow(2 * r, 3);
  }
  if (total == 0 && !scene.fluid.blocks.empty()) {
    diag.error("fluid.blocks",
               "the blocks hold no fluid particles at particle_radius = " + numberText(r) +
                   " m (a block must be at least 2r = " + numberText(2 * r) +
                   " m wide on every axis)");
  } else if (total > kMaxSceneParticles) {
    char about[32];  // three digits: an estimate, not a count
    std::snprintf(about, sizeof about, "%.3g", total);
    diag.error("fluid.blocks", std::string("the blocks hold about ") + about +
                                   " particles at particle_radius = " + numberText(r) +
                                   " m, more than " + numberText(kMaxSceneParticles));
  }
  if (scene.container) {
    const SceneVec size = scene.container->max - scene.container->min;
    // Two layers of wall samples at most 2r apart: below area / r², the bound used.
    const double area = 2 * (size.x() * size.y() + size.y() * size.z() + size.z() * size.x());
    const double samples = area / (r * r);
    char about[32];
    std::snprintf(about, sizeof about, "%.3g", samples);
    if (!(samples <= kMaxSceneParticles))
      diag.error("container", std::string("its walls would take about ") + about +
                                  " boundary particles at particle_radius = " + numberText(r) +
                                  " m, more than " + numberText(kMaxSceneParticles));
  }
}

}  // namespace

void readScene(const Json& root, const SceneReadOptions& options, Diagnostics& diag, Scene& scene) {
  if (!root.is_object()) {
    diag.error("", "expected a JSON object at the top level, got " + describe(root));
    return;
  }
  checkKnownKeys(root, "", keys::kTop, diag);
  const ObjectReader top(root, "", diag);
  readName(top, scene);
  if (const auto d = top.string("description")) scene.description = *d;

  bool radiusOk = false;
  if (const Json* sim = top.object("simulation", /*required=*/true))
    readSimulation(*sim, diag, scene.simulation, radiusOk);

  bool blocksOk = true, sourcesOk = true;
  if (const Json* fluid = top.object("fluid")) {
    readFluid(*fluid, diag, scene.fluid, blocksOk, sourcesOk);
  } else if (top.has("fluid")) {
    blocksOk = false;
  }

  bool containerOk = true;
  if (const Json* container = top.object("container")) {
    scene.container = readContainer(*container, diag);
    containerOk = scene.container.has_value();
  } else if (top.has("container")) {
    containerOk = false;
  }

  if (const Json* bodies = top.array("bodies")) {
    readBodies(*bodies, "bodies", scene.baseDir, diag, scene.bodies);
    if (!bodies->empty() && !options.acceptBodies)
      diag.error("bodies", "rigid bodies are not accepted here");
    // Mesh files are read here, before anything runs, so that a missing,
    // unreadable or unusable mesh is bad input (exit 2), not a failed run.
    for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
      const ShapeType t = scene.bodies[i].shape.type;
      if (t != ShapeType::Convex && t != ShapeType::Mesh) continue;
      MeshBodyError why;
      const double radius = radiusOk ? scene.simulation.particleRadius : 0.01;
      auto mb = makeMeshBody(scene.bodies[i], radius, why);
      if (!mb) {
        diag.error("bodies[" + std::to_string(i) + "]." + why.key, why.message);
        continue;
      }
      scene.bodies[i].geometry = mb->geometry;
      if (!scene.preparedMeshes) scene.preparedMeshes = std::make_shared<PreparedMeshes>();
      scene.preparedMeshes->keep(i, scene.bodies[i], radius, std::move(*mb));
    }
  }

  if (const Json* probes = top.array("probes")) readProbes(*probes, diag, scene.probes);

  if (scene.container && blocksOk) checkBlocksInContainer(scene, diag);
  if (blocksOk && sourcesOk && scene.fluid.blocks.empty() && scene.fluid.emitters.empty())
    diag.error("fluid.blocks",
               "the scene has no fluid: add a block, e.g. "
               "{\"min\": [0, 0, 0], \"max\": [0.2, 0.2, 0.2]}, or an emitter");
  else if (blocksOk && radiusOk && containerOk)
    checkParticleCounts(scene, diag);
  // Across keys, on values each of which was read without a problem.
  if (diag.empty()) checkSceneLimits(scene, diag);
  if (diag.empty()) checkSceneMemory(scene, physicalMemoryBytes(), diag);
}

}  // namespace flotsam::cli
