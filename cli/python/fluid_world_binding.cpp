// FluidDef and FluidWorld for Python: the core's world stepped from a
// script, its particle arrays as numpy views of the core's own memory, and
// the queries (fluid_query.h) over arrays of points.

#include "python/bindings.h"
#include "python/python_errors.h"

#include <flotsam/cli/runner.h>
#include <flotsam/fluid_query.h>
#include <flotsam/fluid_world.h>
#include <flotsam/kernels.h>
#include <flotsam/sampling.h>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace py = pybind11;

namespace flotsam::python {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Three numbers from Python (a list, tuple or array), in SI units.
using Triple = std::array<double, 3>;
Vec3 vec(const Triple& t) { return Vec3(Real(t[0]), Real(t[1]), Real(t[2])); }

// The world a Python call may change: refuses a Scene's, which only the
// Scene steps (its bodies must move with it).
FluidWorld& ownWorld(PyFluidWorld& w, const char* what) {
  if (!w.owned)
    raiseError("Error",
               {std::string("error: FluidWorld.") + what +
                ": this is a Scene's fluid: step it with Scene.step or Scene.advance"},
               1);
  return *w.world;
}

// A numpy view of `count` elements of `columns` values each at `data`,
// owned by `base` (the FluidWorld's Python object, kept alive by the view).
template <class T>
py::array view(const T* data, std::size_t count, std::size_t columns, std::size_t stride,
               py::handle base, bool writable) {
  std::vector<py::ssize_t> shape{py::ssize_t(count)};
  std::vector<py::ssize_t> strides{py::ssize_t(stride)};
  if (columns > 1) {
    shape.push_back(py::ssize_t(columns));
    strides.push_back(py::ssize_t(sizeof(T)));
  }
  py::array a(py::dtype::of<T>(), shape, strides, data, base);
  if (!writable)
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

// Points as an array of shape (..., 3), in double; the leading shape is the
// answer's.
using Points = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::vector<py::ssize_t> leadingShape(const Points& points, const char* what) {
  if (points.ndim() < 1 || points.shape(points.ndim() - 1) != 3)
    raiseError("InputError",
               {std::string("error: ") + what + ": points: expected an array of shape (..., 3), m"},
               2);
  return {points.shape(), points.shape() + points.ndim() - 1};
}

// Answers of `ask` (one optional value or vector per point) over `points`,
// NaN where it has none, with the GIL released; one query index for all.
template <int Width, class Ask>
py::array_t<double> ask(const FluidWorld& world, const Points& points, const char* what, Ask fn,
                        PressureReading reading = PressureReading::LastStep) {
  std::vector<py::ssize_t> shape = leadingShape(points, what);
  const std::size_t n = std::size_t(points.size() / 3);
  if (Width > 1) shape.push_back(Width);
  py::array_t<double> out(shape);
  const double* in = points.data();
  double* o = out.mutable_data();
  {
    py::gil_scoped_release release;
    const FluidQuery query(world, reading);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 x(Real(in[3 * i]), Real(in[3 * i + 1]), Real(in[3 * i + 2]));
      fn(query, x, o + Width * i);
    }
  }
  return out;
}

py::dict statsDict(const StepStats& s) {
  py::dict d;
  d["dt"] = s.dt;
  d["solver_iterations"] = s.solverIterations;
  d["avg_density_error"] = s.avgDensityError;
  d["max_density_error"] = s.maxDensityError;
  d["max_speed"] = s.maxSpeed;
  d["kinetic_energy"] = s.kineticEnergy;
  d["awake_particles"] = s.awakeParticles;
  d["flags"] = s.flags;
  return d;
}

}  // namespace

void bindFluidWorld(py::module_& m) {
  py::class_<FluidDef>(m, "FluidDef",
                       "Settings of a FluidWorld (fluid_world.h, FluidDef), SI units. Every field "
                       "has a default but particle_radius.")
      .def(py::init([](double particleRadius) {
             FluidDef d;
             d.particleRadius = Real(particleRadius);
             return d;
           }),
           py::arg("particle_radius") = 0.0,
           "FluidDef(particle_radius=0.0): the defaults with the particle radius r, m (> 0).")
      .def_readwrite("particle_radius", &FluidDef::particleRadius,
                     "Particle radius r, m, > 0; lattice spacing 2r, support 4r.")
      .def_property(
          "kernel", [](const FluidDef& d) { return std::string(kernelName(d.kernel)); },
          [](FluidDef& d, const std::string& name) {
            const std::optional<KernelType> k = kernelFromName(name);
            if (!k)
              raiseError(
                  "InputError",
                  {"error: FluidDef: kernel = \"" + name + "\": must be \"cubic\" or \"wendland\""},
                  2);
            d.kernel = *k;
          },
          "Smoothing kernel: \"cubic\" (default) or \"wendland\".")
      .def_readwrite("solver", &FluidDef::solver,
                     "Pressure solver: \"dfsph\" (default) or \"wcsph\".")
      .def_readwrite("rest_density", &FluidDef::restDensity, "Rest density, kg/m³, > 0 (1000).")
      .def_readwrite("viscosity", &FluidDef::viscosity, "Kinematic viscosity, m²/s, >= 0 (0.01).")
      .def_readwrite("artificial_viscosity", &FluidDef::artificialViscosity,
                     "Artificial viscosity alpha, 0 to 10 (0: off): pairs closing in feel "
                     "viscosity + alpha h sqrt(|g| h), the stabilisation water at its own "
                     "viscosity (1e-6) needs under DFSPH; 0.3 holds it at rest.")
      .def_readwrite("surface_tension", &FluidDef::surfaceTension,
                     "Cohesion coefficient of surface_tension_model, >= 0 (0).")
      .def_readwrite("surface_tension_model", &FluidDef::surfaceTensionModel,
                     "Surface tension model: \"becker2007\" (default) or \"akinci2013\".")
      .def_readwrite("stiffness", &FluidDef::stiffness, "WCSPH stiffness, m²/s²; 0 derives it (0).")
      .def_readwrite("max_density_error", &FluidDef::maxDensityError,
                     "Target average density error of iterative solvers, fraction of ρ0 (0.001).")
      .def_readwrite("max_iterations", &FluidDef::maxIterations,
                     "Iteration cap of iterative solvers (100).")
      .def_readwrite("cfl", &FluidDef::cfl, "CFL number of the adaptive step (0.4).")
      .def_readwrite("dt_max", &FluidDef::dtMax, "Largest time step, s (0.005).")
      .def_readwrite("fixed_dt", &FluidDef::fixedDt, "Fixed time step, s; 0: adaptive (0).")
      .def_property(
          "gravity",
          [](const FluidDef& d) {
            return Triple{d.gravity.x(), d.gravity.y(), d.gravity.z()};
          },
          [](FluidDef& d, const Triple& g) { d.gravity = vec(g); },
          "Gravity, m/s², 3 values ([0, -9.81, 0]).")
      .def_readwrite("sleep", &FluidDef::sleep,
                     "Let fluid at rest sleep (True); False solves every particle every step "
                     "(so that velocities written back move every particle).");

  py::class_<PyFluidWorld>(
      m, "FluidWorld",
      "The SPH fluid (fluid_world.h). FluidWorld(fluid_def, threads=0). Its particle arrays "
      "(positions, velocities, densities, pressures, ids) are numpy views of the world's own "
      "memory, valid until the next step or change of the particles; copy them to keep them. "
      "One thread at a time: another thread must not read a view or call the world while it "
      "steps (the GIL is released then).")
      .def(py::init([](const FluidDef& def, int threads) {
             Result<std::unique_ptr<FluidWorld>> world = FluidWorld::create(def);
             if (!world) raiseError("InputError", {"error: FluidDef: " + world.error()}, 2);
             PyFluidWorld w;
             w.world = world->get();
             w.owned = std::move(*world);
             w.threads = threads;
             return w;
           }),
           py::arg("fluid_def"), py::arg("threads") = 0,
           "Creates an empty world from a FluidDef; raises InputError naming the setting "
           "that is out of range. threads: threads per step (0: all, or OMP_NUM_THREADS).")
      .def_readwrite("threads", &PyFluidWorld::threads,
                     "Threads per step, >= 0 (0: all the machine's, or OMP_NUM_THREADS).")
      .def(
          "add_block",
          [](PyFluidWorld& w, const Triple& lo, const Triple& hi, const Triple& velocity) {
            return ownWorld(w, "add_block").addBlock(vec(lo), vec(hi), vec(velocity));
          },
          py::arg("lo"), py::arg("hi"), py::arg("velocity") = Triple{0, 0, 0},
          "Fills the box [lo, hi] (m) with particles on a lattice of spacing 2r moving at "
          "`velocity` (m/s); returns how many were added.")
      .def(
          "add_walls",
          [](PyFluidWorld& w, const Triple& lo, const Triple& hi, bool openTop) {
            FluidWorld& world = ownWorld(w, "add_walls");
            std::uint32_t faces = kAllFaces;
            if (openTop) faces &= ~std::uint32_t(topFace(world.def().gravity));
            BoundaryDef def;
            def.localPoints =
                sampleContainerWalls({vec(lo), vec(hi)}, world.def().particleRadius, faces);
            def.reportLoad = false;
            const std::size_t samples = def.localPoints.size();
            (void)world.addBoundary(def);
            return samples;
          },
          py::arg("lo"), py::arg("hi"), py::arg("open_top") = true,
          "Adds the walls of a container whose fluid lives in [lo, hi] (m), as a scene's "
          "`container`, without the lid when open_top; returns the boundary samples added.")
      .def(
          "add_particles",
          [](PyFluidWorld& w, const Points& positions, std::optional<Points> velocities) {
            FluidWorld& world = ownWorld(w, "add_particles");
            leadingShape(positions, "FluidWorld.add_particles");
            const std::size_t n = std::size_t(positions.size() / 3);
            if (velocities && velocities->size() != positions.size())
              raiseError("InputError",
                         {"error: FluidWorld.add_particles: velocities: expected the shape of "
                          "positions, m/s"},
                         2);
            std::vector<Vec3> x(n), v(velocities ? n : 0);
            for (std::size_t i = 0; i < n; ++i) {
              x[i] = Eigen::Map<const Eigen::Vector3d>(positions.data() + 3 * i).cast<Real>();
              if (velocities)
                v[i] = Eigen::Map<const Eigen::Vector3d>(velocities->data() + 3 * i).cast<Real>();
            }
            return world.addParticles(x, v);
          },
          py::arg("positions"), py::arg("velocities") = py::none(),
          "Appends particles at positions (N, 3), m, with velocities (N, 3), m/s (zero when "
          "None); returns the slot of the first.")
      .def(
          "step",
          [](PyFluidWorld& w, double dtLimit) {
            FluidWorld& world = ownWorld(w, "step");
            StepStats stats;
            {
              py::gil_scoped_release release;
              stats = world.step({.dtLimit = dtLimit, .threads = w.threads});
            }
            return statsDict(stats);
          },
          py::arg("dt_limit") = 0.0,
          "Advances one time step (adaptive, at most dt_limit s when > 0) with the GIL "
          "released; returns its figures (dt, solver_iterations, avg/max_density_error, "
          "max_speed, kinetic_energy, awake_particles, flags: nonzero when it went wrong, "
          "fluid_world.h StepFlag). Views taken before it are no longer valid.")
      .def(
          "advance",
          [](PyFluidWorld& w, double seconds) {
            FluidWorld& world = ownWorld(w, "advance");
            const double end = world.time() + seconds;
            const double longest =
                world.def().fixedDt > 0 ? world.def().fixedDt : world.def().dtMax;
            std::uint64_t steps = 0;
            std::uint32_t flags = 0;
            // As a run lands on its frames (runner.h, stepLimitTowards).
            while (end - world.time() > cli::kFrameTimeTolerance * seconds) {
              const double limit = cli::stepLimitTowards(world, end, longest);
              {
                py::gil_scoped_release release;
                flags |= world.step({.dtLimit = limit, .threads = w.threads}).flags;
              }
              ++steps;
              checkSignals();
            }
            py::dict d;
            d["steps"] = steps;
            d["flags"] = flags;
            return d;
          },
          py::arg("seconds"),
          "Steps until `seconds` more have been simulated (the last two steps evened out to "
          "land there, as a run lands on its frames), the GIL released in each step and Ctrl-C "
          "checked between them; returns "
          "{steps, flags} (the flags of every step, or-ed).")
      .def_property_readonly(
          "time", [](const PyFluidWorld& w) { return w.world->time(); }, "Simulated time, s.")
      .def_property_readonly(
          "steps", [](const PyFluidWorld& w) { return w.world->steps(); }, "Steps taken.")
      .def_property_readonly(
          "particle_count", [](const PyFluidWorld& w) { return w.world->particleCount(); },
          "Fluid particles.")
      .def_property_readonly(
          "boundary_particle_count",
          [](const PyFluidWorld& w) { return w.world->boundaryParticleCount(); },
          "Boundary samples of every set.")
      .def_property_readonly(
          "particle_mass", [](const PyFluidWorld& w) { return double(w.world->particleMass()); },
          "Mass of a fluid particle, kg.")
      .def_property_readonly(
          "particle_radius",
          [](const PyFluidWorld& w) { return double(w.world->def().particleRadius); },
          "Particle radius r, m.")
      .def(
          "positions",
          [](py::object self) {
            const PyFluidWorld& w = self.cast<const PyFluidWorld&>();
            const auto x = w.world->positions();
            return view(x.empty() ? nullptr : x.data()->data(), x.size(), 3, sizeof(Vec3), self,
                        false);
          },
          "Positions, m: a read-only (N, 3) view of the world's memory, valid until the next "
          "step.")
      .def(
          "velocities",
          [](py::object self, bool writable) {
            PyFluidWorld& w = self.cast<PyFluidWorld&>();
            const auto v = writable
                               ? ownWorld(w, "velocities").correctableVelocities()
                               : std::span<Vec3>(const_cast<Vec3*>(w.world->velocities().data()),
                                                 w.world->velocities().size());
            return view(v.empty() ? nullptr : v.data()->data(), v.size(), 3, sizeof(Vec3), self,
                        writable);
          },
          py::arg("writable") = false,
          "Velocities, m/s: an (N, 3) view of the world's memory, valid until the next step; "
          "with writable=True, what is written into it is the velocity the next step starts "
          "from (a sleeping particle stays asleep: FluidDef.sleep = False moves them all).")
      .def(
          "densities",
          [](py::object self) {
            const PyFluidWorld& w = self.cast<const PyFluidWorld&>();
            const auto r = w.world->densities();
            return view(r.data(), r.size(), 1, sizeof(Real), self, false);
          },
          "Densities of the last step, kg/m³: a read-only (N,) view, valid until the next step.")
      .def(
          "pressures",
          [](py::object self) {
            const PyFluidWorld& w = self.cast<const PyFluidWorld&>();
            const auto p = w.world->pressures();
            return view(p.data(), p.size(), 1, sizeof(Real), self, false);
          },
          "Pressures of the last step, Pa: a read-only (N,) view, valid until the next step.")
      .def(
          "start_pressure_average",
          [](PyFluidWorld& w) { ownWorld(w, "start_pressure_average").startPressureAverage(); },
          "Starts (or starts again) each particle's time average of its pressure: every step "
          "from now on adds its pressure times its dt (a single step's pressure is noisy).")
      .def(
          "averaged_pressures",
          [](const PyFluidWorld& w) {
            const std::vector<Real> p = w.world->averagedPressures();
            py::array_t<double> out(py::ssize_t(p.size()));
            double* o = out.mutable_data();
            for (std::size_t i = 0; i < p.size(); ++i) o[i] = double(p[i]);
            return out;
          },
          "Each particle's pressure averaged over its steps since start_pressure_average(), "
          "Pa, slot order as pressures(): a (N,) copy; the last step's pressure where no step "
          "has run since, and for all before the first start.")
      .def(
          "ids",
          [](py::object self) {
            const PyFluidWorld& w = self.cast<const PyFluidWorld&>();
            const auto id = w.world->ids();
            return view(id.data(), id.size(), 1, sizeof(std::uint32_t), self, false);
          },
          "Each slot's particle id (its creation index, stable across steps as slots are "
          "reordered): a read-only (N,) uint32 view, valid until the next step.")
      .def(
          "_data_address",
          [](const PyFluidWorld& w, const std::string& array) -> std::uintptr_t {
            if (array == "positions") return std::uintptr_t(w.world->positions().data());
            if (array == "velocities") return std::uintptr_t(w.world->velocities().data());
            if (array == "densities") return std::uintptr_t(w.world->densities().data());
            if (array == "pressures") return std::uintptr_t(w.world->pressures().data());
            if (array == "ids") return std::uintptr_t(w.world->ids().data());
            raiseError("InputError", {"error: _data_address: unknown array " + array}, 2);
          },
          py::arg("array"),
          "The address of a particle array in the core's memory (for checking that the views "
          "alias it).")
      .def(
          "state_hash", [](const PyFluidWorld& w) { return w.world->stateHash(); },
          "Fixed-order hash of positions and velocities, for determinism checks.")
      .def(
          "surface_height",
          [](const PyFluidWorld& w, const Points& at) {
            return ask<1>(*w.world, at, "FluidWorld.surface_height",
                          [](const FluidQuery& q, const Vec3& x, double* o) {
                            const auto h = q.surfaceHeight(x);
                            o[0] = h ? double(*h) : kNaN;
                          });
          },
          py::arg("at"),
          "Height of the water surface (fluid fraction 1/2) in the vertical column through "
          "each point of `at` (..., 3), m, along up; NaN where the column holds no water.")
      .def(
          "water_top",
          [](const PyFluidWorld& w, const Points& at) {
            return ask<1>(*w.world, at, "FluidWorld.water_top",
                          [](const FluidQuery& q, const Vec3& x, double* o) {
                            const auto h = q.waterTop(x);
                            o[0] = h ? double(*h) : kNaN;
                          });
          },
          py::arg("at"),
          "The top of the water through each point (a scene's height probe: the highest "
          "particle within 2r of the vertical line, plus r), m; NaN where there is none.")
      .def(
          "velocity_at",
          [](const PyFluidWorld& w, const Points& at) {
            return ask<3>(*w.world, at, "FluidWorld.velocity_at",
                          [](const FluidQuery& q, const Vec3& x, double* o) {
                            const auto v = q.velocity(x);
                            for (int k = 0; k < 3; ++k) o[k] = v ? double((*v)[k]) : kNaN;
                          });
          },
          py::arg("at"),
          "The fluid's velocity (Shepard-normalised SPH mean) at each point of `at` (..., 3), "
          "m/s, shape (..., 3); NaN where no particle is within 4r.")
      .def(
          "pressure_at",
          [](const PyFluidWorld& w, const Points& at, bool averaged) {
            return ask<1>(
                *w.world, at, "FluidWorld.pressure_at",
                [](const FluidQuery& q, const Vec3& x, double* o) {
                  const auto p = q.pressure(x);
                  o[0] = p ? double(*p) : kNaN;
                },
                averaged ? PressureReading::Averaged : PressureReading::LastStep);
          },
          py::arg("at"), py::arg("averaged") = false,
          "The fluid's pressure at each point of `at` (..., 3), Pa (also on a wall or a body's "
          "face), from the last step's pressures or, with averaged=True, from their time "
          "averages since start_pressure_average(); NaN where no particle is within 4r.");
}

}  // namespace flotsam::python
