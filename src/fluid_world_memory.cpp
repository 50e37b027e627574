// FluidWorld::memory: every heap array of the fluid, by what it grows with.
#include <flotsam/fluid_world.h>

#include "forces/viscosity_weiler2018.h"
#include "solvers/pressure_solver.h"
#include "world_state.h"

#include <utility>

namespace flotsam {

std::vector<MemoryItem> FluidWorld::memory() const {
  const WorldState& s = *m_s;
  std::vector<MemoryItem> out;
  auto add = [&](const char* name, MemoryScale scale, std::size_t bytes) {
    out.push_back({name, scale, bytes});
  };
  using S = MemoryScale;
  // The particles' attributes and per-particle scratch.
  add("x", S::Particle, capacityBytes(s.x));
  add("v", S::Particle, capacityBytes(s.v));
  add("a", S::Particle, capacityBytes(s.a));
  add("rho", S::Particle, capacityBytes(s.rho));
  add("p", S::Particle, capacityBytes(s.p));
  add("volume", S::Particle, capacityBytes(s.volume));
  add("id", S::Particle, capacityBytes(s.id));
  add("solver state (scratch0, scratch1)", S::Particle,
      capacityBytes(s.scratch0) + capacityBytes(s.scratch1));
  add("sleep state (asleep, rest time, density, pressure, anchor)", S::Particle,
      capacityBytes(s.asleep) + capacityBytes(s.restTime) + capacityBytes(s.sleepDensity) +
          capacityBytes(s.restPressure) + capacityBytes(s.restAnchor));
  add("sleep scratch", S::Particle, capacityBytes(s.sleepChange));
  add("work costs (all, awake)", S::Particle,
      capacityBytes(s.workCosts) + capacityBytes(s.awakeCosts));
  add("vorticity (omega, next)", S::Particle, capacityBytes(s.omega) + capacityBytes(s.omegaNext));
  add("pressure average (sum, time)", S::Particle,
      capacityBytes(s.pressureSum) + capacityBytes(s.pressureTime));
  add("emitters' and drains' scratch", S::Particle,
      capacityBytes(s.removeFlags) + capacityBytes(s.held));
  add("fluid grid: points", S::Particle, s.fluidGrid.pointBytes());
  add("fluid lists: begin, end", S::Particle,
      capacityBytes(s.fluidNbrs.begin) + capacityBytes(s.fluidNbrs.end));
  add("boundary lists: begin, end", S::Particle,
      capacityBytes(s.boundaryNbrs.begin) + capacityBytes(s.boundaryNbrs.end));
  add("surface normals (akinci2013)", S::Particle, capacityBytes(m_surfaceNormals));
  if (m_viscous) {
    const ImplicitViscosityScratch& v = *m_viscous;
    add("implicit viscosity scratch", S::Particle,
        capacityBytes(v.residual) + capacityBytes(v.direction) + capacityBytes(v.product) +
            capacityBytes(v.preconditioned) + capacityBytes(v.solution) + capacityBytes(v.rhs) +
            capacityBytes(v.inverseDiagonal) + capacityBytes(v.blockSums));
  }
  // Pairs.
  add("fluid pairs: indices", S::FluidPair, capacityBytes(s.fluidNbrs.indices));
  add("fluid pairs: distances, gradient scales", S::FluidPair,
      capacityBytes(s.fluidNbrs.distances2) + capacityBytes(s.fluidGradScale));
  add("boundary pairs: indices", S::BoundaryPair, capacityBytes(s.boundaryNbrs.indices));
  add("boundary pairs: distances, gradient scales", S::BoundaryPair,
      capacityBytes(s.boundaryNbrs.distances2) + capacityBytes(s.boundaryGradScale));
  add("boundary pairs: accelerations (loads)", S::BoundaryPair, capacityBytes(s.boundaryPairAccel));
  // Boundary samples: the sets, and this step's gathering of them.
  std::size_t sets = 0, setGrids = 0, covers = 0;
  for (const BoundarySlot& set : s.sets) {
    sets += capacityBytes(set.local) + capacityBytes(set.volume) + capacityBytes(set.world) +
            capacityBytes(set.hidden);
    setGrids += set.localGrid.pointBytes() + set.localGrid.cellBytes();
    covers += capacityBytes(set.cover);
  }
  add("boundary sets: samples (local, world, volume, hidden)", S::Sample, sets);
  add("boundary sets: local grids", S::Sample, setGrids);
  add("gathered samples (x, v, psi, set, kept)", S::Sample,
      capacityBytes(s.bx) + capacityBytes(s.bv) + capacityBytes(s.bpsi) + capacityBytes(s.bset) +
          capacityBytes(s.sampleKept));
  add("boundary grid: points", S::Sample, s.boundaryGrid.pointBytes());
  add("static sample index", S::Sample, capacityBytes(s.staticIndex.entries));
  // Cells.
  add("fluid grid: cells", S::Cell, s.fluidGrid.cellBytes() + capacityBytes(s.nearFluid));
  add("boundary grid: cells", S::Cell, s.boundaryGrid.cellBytes());
  add("static sample index: cells", S::Cell, capacityBytes(s.staticIndex.start));
  // The rest.
  std::size_t threads = 0;
  for (const NeighborLists* lists : {&s.fluidNbrs, &s.boundaryNbrs})
    for (const NeighborLists::ThreadScratch& t : lists->threadScratch)
      threads += capacityBytes(t.candidate) + capacityBytes(t.cx) + capacityBytes(t.cy) +
                 capacityBytes(t.cz) + capacityBytes(t.d2) + capacityBytes(t.runs) +
                 capacityBytes(t.keptAt) + capacityBytes(t.keptD2);
  add("neighbour search: thread buffers", S::Other,
      threads + capacityBytes(s.fluidNbrs.threadScratch) +
          capacityBytes(s.boundaryNbrs.threadScratch));
  std::size_t emitters = capacityBytes(s.emitters);
  for (const EmitterRun& e : s.emitters) emitters += capacityBytes(e.layer);
  add("emitters", S::Other, emitters);
  add("bodies' covers of the walls", S::Other, covers);
  add("diagnostics", S::Other, capacityBytes(s.diagnosticBlocks));
  m_solver->addMemory(out);
  return out;
}

}  // namespace flotsam
