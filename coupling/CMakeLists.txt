# Mesh files come in through assimp and the leak guard asks libccd; both stay
# private to the coupling (src/ never sees them). Debian ships a config
# package for each: assimp::assimp, and libccd's un-namespaced target `ccd`
# (built in double precision: leak_guard.cpp converts at the call).
find_package(assimp 5.2 CONFIG REQUIRED)
find_package(ccd 2.0 CONFIG REQUIRED)

add_library(flotsam_coupling
  src/fluid_coupling.cpp
  src/fluid_coupling_bodies.cpp
  src/fluid_coupling_tick.cpp
  src/fluid_coupling_subcycle.cpp
  src/fluid_coupling_snapshot.cpp
  src/bullet_state.cpp
  src/bullet_broadphase_state.cpp
  src/shape_sampling.cpp
  src/shape_distance.cpp
  src/sample_volumes.cpp
  src/static_walls.cpp
  src/world_watch.cpp
  src/tank.cpp
  src/mesh.cpp
  src/mesh_io.cpp
  src/isolated_call.cpp
  src/mesh_container.cpp
  src/mesh_mass.cpp
  src/mesh_query.cpp
  src/mesh_sampling.cpp
  src/mesh_surface_points.cpp
  src/mesh_layers.cpp
  src/leak_guard.cpp
  src/body_guard.cpp
  src/body_watch.cpp
)
add_library(flotsam::coupling ALIAS flotsam_coupling)
set_target_properties(flotsam_coupling PROPERTIES EXPORT_NAME coupling POSITION_INDEPENDENT_CODE ON)
target_include_directories(flotsam_coupling PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(flotsam_coupling PUBLIC flotsam::fluid Bullet::Bullet PRIVATE assimp::assimp ccd)
# The core's private headers the coupling shares (src/invariants.h,
# src/slot_pool.h); never its state or solvers.
target_include_directories(flotsam_coupling PRIVATE ${PROJECT_SOURCE_DIR}/src)
if(FLOTSAM_VALIDATE OR FLOTSAM_SANITIZE OR FLOTSAM_FUZZ)
  target_compile_definitions(flotsam_coupling PUBLIC FLOTSAM_VALIDATE)
endif()
flotsam_set_warnings(flotsam_coupling)
