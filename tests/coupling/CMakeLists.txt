# Tests of the coupling (flotsam::coupling), one executable per subject.
flotsam_add_test(test_static_walls unit flotsam::coupling test_static_walls.cpp)
flotsam_add_test(test_shape_sampling unit flotsam::coupling test_shape_sampling.cpp)
target_include_directories(test_shape_sampling PRIVATE ${PROJECT_SOURCE_DIR}/src)
flotsam_add_test(test_tank unit flotsam::coupling test_tank.cpp)
# Tanks, and shapes floating and held in them; curved bodies float low and
# held shapes feel other than Archimedes' load (known defect: README).
flotsam_add_test_with_known_defects(test_tank_physics physics flotsam::coupling
  "Shapes/HeldShape.*:FloatingShape.FloatsACapsuleLyingAlongXAtArchimedesDraftWhenHalfDense"
  test_tank_physics.cpp)
flotsam_add_test(test_coupling_api unit flotsam::coupling test_coupling_api.cpp)
flotsam_add_test(test_coupling_snapshot regression flotsam::coupling test_coupling_snapshot.cpp)
flotsam_add_test(test_embedding unit flotsam::coupling test_embedding.cpp)
# The frame budget under a teleport: a capped tick, the fluid behind, slow motion.
flotsam_add_test(test_frame_cap physics flotsam::coupling test_frame_cap.cpp)
flotsam_add_test(test_body_watch unit flotsam::coupling test_body_watch.cpp)
# What a game does to its world (remove, delete, rescale, teleport, gravity,
# callbacks, lifetimes) and what the coupling does about it.
flotsam_add_test(test_game_contract unit flotsam::coupling test_game_contract.cpp)
# Compiled with the NDEBUG opposite to the library's, as a Debug game links a
# Release library: the abort default must follow the library's.
set(library_debug "$<NOT:$<OR:$<CONFIG:Release>,$<CONFIG:RelWithDebInfo>,$<CONFIG:MinSizeRel>>>")
target_compile_definitions(test_game_contract PRIVATE FLOTSAM_TEST_LIBRARY_DEBUG=${library_debug})
target_compile_options(test_game_contract PRIVATE $<IF:${library_debug},-DNDEBUG,-UNDEBUG>)
flotsam_add_test(test_coupling_physics physics flotsam::coupling test_coupling_physics.cpp)
flotsam_add_test(test_coupling_bodies physics flotsam::coupling test_coupling_bodies.cpp)
# DFSPH's strong coupling: the density sweep 0.001–100 ρ0 and a heavy landing.
flotsam_add_test(test_strong_coupling physics flotsam::coupling test_strong_coupling.cpp)
# Triangle meshes, a file per subject (mass properties, the checks for a
# dynamic body, loading, sampling, queries) and the leak guard; the mesh
# assets are read from the source tree (mesh_test_util.h).
foreach(subject mesh_mass mesh_topology mesh_loading mesh_sampling mesh_query leak_guard)
  flotsam_add_test(test_${subject} unit flotsam::coupling test_${subject}.cpp)
  target_compile_definitions(test_${subject} PRIVATE FLOTSAM_MESH_DIR="${PROJECT_SOURCE_DIR}/assets/meshes")
endforeach()
# The guard of a mesh body (coupling/src/body_guard.h) against the mesh query.
target_include_directories(test_leak_guard PRIVATE ${PROJECT_SOURCE_DIR}/coupling/src)
# The generator of assets/meshes/ and a check that the committed files are its output.
add_executable(make_meshes ${PROJECT_SOURCE_DIR}/assets/meshes/make_meshes.cpp)
target_compile_features(make_meshes PRIVATE cxx_std_20)
flotsam_set_warnings(make_meshes)
add_test(NAME mesh_assets_match_generator
         COMMAND make_meshes --check ${PROJECT_SOURCE_DIR}/assets/meshes)
set_tests_properties(mesh_assets_match_generator PROPERTIES LABELS unit)
add_dependencies(unit_tests make_meshes)
# Mesh files that lie about their sizes, and degenerate geometry.
flotsam_add_test(test_mesh_files unit flotsam::coupling test_mesh_files.cpp)
# The child process that third-party readers run in (coupling/src/isolated_call.h).
flotsam_add_test(test_isolated_call unit flotsam::coupling test_isolated_call.cpp)
target_include_directories(test_isolated_call PRIVATE ${PROJECT_SOURCE_DIR}/coupling/src)
# Particle sleeping leaves a floating crate where the all-awake run floats it.
flotsam_add_test(test_sleep_floating physics flotsam::coupling test_sleep_floating.cpp)
# Loads on bodies that meet other boundaries (a box closing a tank's end),
# and dense crates landing on the floor (known defect: README).
flotsam_add_test_with_known_defects(test_boundary_contact physics flotsam::coupling
  "Densities/SinkingCrate.*:HeldCrate.*" test_boundary_contact.cpp)
