# Tests of the scene reader, the run loop and its writers (flotsam::scene) and
# of the `flotsam` program itself. All are `unit`: tiny scenes, milliseconds
# to a fraction of a second each.
function(flotsam_cli_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE flotsam::scene GTest::gtest_main)
  flotsam_set_warnings(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endfunction()

flotsam_cli_test(test_scene test_scene.cpp)
flotsam_cli_test(test_writers test_writers.cpp)
flotsam_cli_test(test_runner test_runner.cpp)

# Runs the built program on scenes written to a temporary folder.
flotsam_cli_test(test_cli_exit_codes test_cli_exit_codes.cpp)
target_compile_definitions(test_cli_exit_codes PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
add_dependencies(test_cli_exit_codes flotsam)
