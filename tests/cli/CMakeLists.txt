# Tests of the scene reader, the run loop and its writers (flotsam::scene) and
# of the `flotsam` program itself. All are `unit`: tiny scenes, milliseconds
# to a fraction of a second each.
flotsam_add_test(test_scene unit flotsam::scene test_scene.cpp)
flotsam_add_test(test_writers unit flotsam::scene test_writers.cpp)
target_link_libraries(test_writers PRIVATE ZLIB::ZLIB)
flotsam_add_test(test_runner unit flotsam::scene test_runner.cpp)

# Runs the built program on scenes written to a temporary folder.
flotsam_add_test(test_cli_exit_codes unit flotsam::scene test_cli_exit_codes.cpp)
target_compile_definitions(test_cli_exit_codes PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
add_dependencies(test_cli_exit_codes flotsam)

# Scenes with mesh bodies (assets/ read from the source tree).
flotsam_add_test(test_mesh_scenes physics flotsam::scene test_mesh_scenes.cpp)
target_link_libraries(test_mesh_scenes PRIVATE flotsam::coupling)
target_compile_definitions(test_mesh_scenes PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
