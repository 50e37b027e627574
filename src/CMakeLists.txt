add_library(flotsam_fluid
  kernels/kernels.cpp
  neighbors/neighbor_search.cpp
  sampling/sampling.cpp
  neighbors/reorder.cpp
  boundary/akinci2012.cpp
  boundary/volume_fit.cpp
  boundary/boundary_sets.cpp
  boundary/boundary_loads.cpp
  density.cpp
  forces/non_pressure.cpp
  forces/surface_tension_akinci2013.cpp
  forces/viscosity_weiler2018.cpp
  forces/air_drag_gissler2017.cpp
  forces/vorticity_bender2017.cpp
  solvers/registry.cpp
  solvers/wcsph.cpp
  solvers/dfsph.cpp
  solvers/dfsph_rigid_coupling.cpp
  integration.cpp
  time_step.cpp
  diagnostics.cpp
  sleep.cpp
  fluid_def.cpp
  fluid_world.cpp
  particles.cpp
  sources.cpp
  fluid_world_memory.cpp
  fluid_world_snapshot.cpp
  snapshot.cpp
  thread_pool.cpp
  fluid_query.cpp
)
add_library(flotsam::fluid ALIAS flotsam_fluid)
set_target_properties(flotsam_fluid PROPERTIES EXPORT_NAME fluid POSITION_INDEPENDENT_CODE ON)
target_compile_features(flotsam_fluid PUBLIC cxx_std_20)
target_include_directories(flotsam_fluid PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The private headers, by their path under src/ ("boundary/boundary_sets.h").
target_include_directories(flotsam_fluid PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flotsam_fluid PUBLIC Eigen3::Eigen Threads::Threads)
if(FLOTSAM_DOUBLE)
  target_compile_definitions(flotsam_fluid PUBLIC FLOTSAM_DOUBLE)
endif()
# FLOTSAM_ASSERT (src/invariants.h) is on without NDEBUG; these builds turn
# it on in Release too. PUBLIC, so that code inlined from the core into its
# users checks the same invariants.
if(FLOTSAM_VALIDATE OR FLOTSAM_SANITIZE OR FLOTSAM_FUZZ)
  target_compile_definitions(flotsam_fluid PUBLIC FLOTSAM_VALIDATE)
endif()
flotsam_set_warnings(flotsam_fluid)
