# Tests of the fluid core (flotsam::fluid). One executable per subject; the
# label says how long its tests take and what they check (see /work/shared/style.md):
#   unit        milliseconds each: kernels, neighbour search, densities, the API
#   physics     seconds each: conservation, hydrostatics, dam break
#   regression  determinism across thread counts, pinned state hash
#
# OMP_WAIT_POLICY=PASSIVE: OpenMP's default spin-waiting at barriers assumes
# a core per thread. On a 2-core CI runner shared with other test processes
# (ctest -j) a spinning thread starves the one it waits for: the tank test
# took 3–6× longer that way. Passive waiting costs a little on an idle
# machine and changes no result (the core's sums do not depend on timing).
function(flotsam_fluid_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE flotsam::fluid GTest::gtest_main OpenMP::OpenMP_CXX)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  flotsam_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS ${label} ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endfunction()

flotsam_fluid_test(test_kernels unit test_kernels.cpp)
flotsam_fluid_test(test_neighbors unit test_neighbors.cpp)
flotsam_fluid_test(test_density unit test_density.cpp)
flotsam_fluid_test(test_world_api unit test_world_api.cpp)
flotsam_fluid_test(test_conservation physics test_conservation.cpp)
flotsam_fluid_test(test_wcsph_physics physics test_wcsph_physics.cpp)
flotsam_fluid_test(test_determinism regression test_determinism.cpp)
