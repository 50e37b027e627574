# Tests of the fluid core (flotsam::fluid), one executable per subject.
flotsam_add_test(test_kernels unit flotsam::fluid test_kernels.cpp)
flotsam_add_test(test_task_system unit flotsam::fluid test_task_system.cpp)
flotsam_add_test(test_neighbors unit flotsam::fluid test_neighbors.cpp)
flotsam_add_test(test_density unit flotsam::fluid test_density.cpp)
flotsam_add_test(test_world_api unit flotsam::fluid test_world_api.cpp)
# A container's samples that a body held still covers leave the step.
flotsam_add_test(test_boundary_cover unit flotsam::fluid test_boundary_cover.cpp)
flotsam_add_test(test_fluid_query unit flotsam::fluid test_fluid_query.cpp)
# The settled pressure misses the probes' 2% target (README, "Known defects").
flotsam_add_test_with_known_defects(test_fluid_query_physics physics flotsam::fluid
  "FluidQuery.ReadsHydrostaticPressureWithinTwoPercentInTheWaterAndOnTheWalls"
  test_fluid_query_physics.cpp)
flotsam_add_test(test_invariants unit flotsam::fluid test_invariants.cpp)
flotsam_add_test(test_result unit flotsam::fluid test_result.cpp)
flotsam_add_test(test_conservation physics flotsam::fluid test_conservation.cpp)
flotsam_add_test(test_wcsph_physics physics flotsam::fluid test_wcsph_physics.cpp)
flotsam_add_test(test_sources unit flotsam::fluid test_sources.cpp)
flotsam_add_test(test_determinism regression flotsam::fluid test_determinism.cpp)
flotsam_add_test(test_snapshot regression flotsam::fluid test_snapshot.cpp)
flotsam_add_test(test_dfsph physics flotsam::fluid test_dfsph.cpp)
flotsam_add_test(test_implicit_viscosity physics flotsam::fluid test_implicit_viscosity.cpp)
# Stability at the extremes: a column 100 particles deep, ν up to 10 m²/s, a
# 10 m/s impact. Known defect (README, "Known defects"): DFSPH's pressure in
# the 100-deep column is not the hydrostatic one.
flotsam_add_test_with_known_defects(test_extremes physics flotsam::fluid
  "Solvers/TallColumn.HoldsHydrostaticPressureWhenOneHundredParticlesDeep/dfsph"
  test_extremes.cpp)
# Tests of the core's internals (kernels, neighbour search, Akinci volumes) read
# its private headers from src/, as a user's code never does.
foreach(target test_kernels test_task_system test_neighbors test_invariants test_density test_world_api test_conservation test_dfsph test_fluid_query test_determinism)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src)
endforeach()
# Particle sleeping: a settled tank asleep at hydrostatic pressure, waking.
flotsam_add_test(test_sleep physics flotsam::fluid test_sleep.cpp)
# Water left at rest gains no energy, also across a step cut short. Known
# defect (README, "Known defects"): at water's viscosity without the
# artificial viscosity it boils and blows up under both solvers.
flotsam_add_test_with_known_defects(test_water_at_rest physics flotsam::fluid
  "Solvers/WaterAtRest.GainsNoEnergy/dfsph_water:Solvers/WaterAtRest.GainsNoEnergy/wcsph_water"
  test_water_at_rest.cpp)
# Air drag (Gissler et al. 2017): terminal speeds against the drag law.
flotsam_add_test(test_air_drag physics flotsam::fluid test_air_drag.cpp)
# The micropolar vorticity model: a Taylor–Green vortex's energy decay.
flotsam_add_test(test_vorticity physics flotsam::fluid test_vorticity.cpp)
# Surface tension and adhesion (Akinci et al. 2013): a droplet's oscillation
# against Rayleigh's, a cube turning round, wetting growing with adhesion.
flotsam_add_test(test_surface_tension physics flotsam::fluid test_surface_tension.cpp)
# Highly viscous flows under the implicit viscosity against their analytic
# truths: plane Poiseuille flow, a viscous gravity current (Huppert 1982),
# the solve's convergence and dissipation from ν = 1 to 10⁹ m²/s.
flotsam_add_test(test_viscous_flows physics flotsam::fluid test_viscous_flows.cpp)
