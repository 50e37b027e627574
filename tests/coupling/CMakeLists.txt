# Tests of the coupling (flotsam::coupling). One executable per subject; the
# label says how long its tests take and what they check (see /work/shared/style.md):
#   unit     milliseconds each: Bullet glue, shape sampling, the embedding contract
#   physics  seconds each: Archimedes, submerged load, stability, momentum
#
# OMP_WAIT_POLICY=PASSIVE: OpenMP's default spin-waiting at barriers assumes
# a core per thread; on a 2-core CI runner shared with other test processes
# a spinning thread starves the one it waits for (see tests/fluid/CMakeLists.txt).
function(flotsam_coupling_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE flotsam::coupling GTest::gtest_main OpenMP::OpenMP_CXX)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  flotsam_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS ${label} ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endfunction()

flotsam_coupling_test(test_coupling unit test_static_walls.cpp)
flotsam_coupling_test(test_shape_sampling unit test_shape_sampling.cpp)
flotsam_coupling_test(test_coupling_api unit test_coupling_api.cpp)
flotsam_coupling_test(test_coupling_physics physics test_coupling_physics.cpp)
