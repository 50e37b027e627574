# Tests of the scene reader, the run loop and its writers (flotsam::scene) and
# of the `flotsam` program itself. All are `unit`: tiny scenes, milliseconds
# to a fraction of a second each.
# The scene reader by subject: defaults, keys, files and --set; bad input;
# bodies (scene_test_util.h holds their scenes).
flotsam_add_test(test_scene unit flotsam::scene test_scene.cpp)
flotsam_add_test(test_scene_errors unit flotsam::scene test_scene_errors.cpp)
# The container's Bullet walls: where the sampled walls are, and a fast body stopped.
flotsam_add_test(test_container_walls unit flotsam::scene test_container_walls.cpp)
# Scene probes and probes.csv.
flotsam_add_test(test_probes unit flotsam::scene test_probes.cpp)
target_compile_definitions(test_probes PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
add_dependencies(test_probes flotsam)
flotsam_add_test(test_scene_bodies unit flotsam::scene test_scene_bodies.cpp)
# Emitters and drains: the keys, their refusals (check and run), memory, a run.
flotsam_add_test(test_scene_sources unit flotsam::scene test_scene_sources.cpp)
target_compile_definitions(test_scene_sources PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
add_dependencies(test_scene_sources flotsam)
# A channel with an inlet and a drain in steady state (mass balance), ~2 s.
flotsam_add_test(test_river_scene physics flotsam::scene test_river_scene.cpp)
target_compile_definitions(test_river_scene PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
# The writers and the page are private to flotsam::scene: these tests reach
# them through the source tree (cli/output/).
set(flotsam_cli_private ${PROJECT_SOURCE_DIR}/cli)
flotsam_add_test(test_writers unit flotsam::scene test_writers.cpp)
target_link_libraries(test_writers PRIVATE ZLIB::ZLIB)
target_include_directories(test_writers PRIVATE ${flotsam_cli_private})
flotsam_add_test(test_runner unit flotsam::scene test_runner.cpp)

# Runs the built program on scenes written to a temporary folder.
flotsam_add_test(test_cli_exit_codes unit flotsam::scene test_cli_exit_codes.cpp)
target_compile_definitions(test_cli_exit_codes PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
add_dependencies(test_cli_exit_codes flotsam)
# The program under faults: bodies thrown out, a full disk (a file-size
# limit), two runs into one folder, signals, stale frames.
flotsam_add_test(test_run_faults unit flotsam::scene test_run_faults.cpp)
target_compile_definitions(test_run_faults PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
target_link_libraries(test_run_faults PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_run_faults flotsam)

# Scenes with mesh bodies (assets/ read from the source tree).
flotsam_add_test(test_mesh_scenes physics flotsam::scene test_mesh_scenes.cpp)
target_link_libraries(test_mesh_scenes PRIVATE flotsam::coupling)
target_compile_definitions(test_mesh_scenes PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")

# Stability at the extremes through scenes: time steps past their limits,
# 0.05 and 20 ρ0 bodies, a 10 m/s entry. Known defect (README, "Known
# defects"): rows that gained energy are written before a blow-up is
# flagged.
flotsam_add_test_with_known_defects(test_extremes_scenes physics flotsam::scene
  "SolversAndSteps/StepLimits.HoldsOrStopsAsDivergedWithValidOutputsAndNoEnergyGained/wcsph_CflTenTimesTheLimit:SolversAndSteps/StepLimits.HoldsOrStopsAsDivergedWithValidOutputsAndNoEnergyGained/dfsph_FixedStepFarPastTheLimits"
  test_extremes_scenes.cpp)
target_link_libraries(test_extremes_scenes PRIVATE nlohmann_json::nlohmann_json)

# Bodies stacked in a filled tank, a 0.001 ρ0 brick released under water,
# and every shipped scene with bodies, under the default solver (strong
# coupling); assets/ from the source tree.
flotsam_add_test(test_strong_coupling_scenes physics flotsam::scene test_strong_coupling_scenes.cpp)
target_compile_definitions(test_strong_coupling_scenes PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")

# The mud scene (ν = 2 m²/s, implicit viscosity, a light crate on it):
# Stokes speeds, a free body's friction limit inside the viscous solve; the
# honey scene's thread, slower than free fall, every particle kept.
flotsam_add_test(test_viscous_scenes physics flotsam::scene test_viscous_scenes.cpp)
target_compile_definitions(test_viscous_scenes PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
# The Valley: a flood through a terrain mesh carrying 650 bricks.
flotsam_add_test(test_valley_scene physics flotsam::scene test_valley_scene.cpp)
target_compile_definitions(test_valley_scene PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")

# Hostile input: generated scenes refused with exit 2 and their
# key, or read in near-linear time; check and run agree.
flotsam_add_test(test_hostile_input unit flotsam::scene test_hostile_input.cpp)
target_compile_definitions(test_hostile_input PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
add_dependencies(test_hostile_input flotsam)
# The hostile scenes that take the program seconds (60 MB of brackets, a
# convex boat, a far body, thousands of bodies).
flotsam_add_test(test_hostile_scenes physics flotsam::scene test_hostile_scenes.cpp)
target_compile_definitions(test_hostile_scenes PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>"
  FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
add_dependencies(test_hostile_scenes flotsam)

# --html: the recorder, the page, and view.html after runs that finished,
# diverged or were interrupted.
flotsam_add_test(test_html_viewer unit flotsam::scene test_html_viewer.cpp)
target_include_directories(test_html_viewer PRIVATE ${flotsam_cli_private})
target_compile_definitions(test_html_viewer PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
target_link_libraries(test_html_viewer PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_html_viewer flotsam)
# view.html in headless Chromium (seconds: the browser starts three times);
# skipped, with the reason, where Chromium cannot start.
flotsam_add_test(test_viewer_browser physics flotsam::scene test_viewer_browser.cpp)
target_compile_definitions(test_viewer_browser PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
target_link_libraries(test_viewer_browser PRIVATE ZLIB::ZLIB)
add_dependencies(test_viewer_browser flotsam)
# The preview frames' captions: time, name, legend.
flotsam_add_test(test_preview_captions unit flotsam::scene test_preview_captions.cpp)
target_include_directories(test_preview_captions PRIVATE ${flotsam_cli_private})
target_compile_definitions(test_preview_captions PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
target_link_libraries(test_preview_captions PRIVATE ZLIB::ZLIB)
add_dependencies(test_preview_captions flotsam)
# --surface: a settled tank's reconstructed surface against its geometry
# (skipped in a build without OpenVDB).
flotsam_add_test(test_surface physics flotsam::scene test_surface.cpp)

# The VTK frames read by another program: meshio (Debian's python3-meshio,
# for Debian's own python3, which is looked for first), checked against
# fluid.csv; skipped with a message where meshio is missing.
find_program(FLOTSAM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(FLOTSAM_PYTHON3 NAMES python3)
flotsam_add_test(test_frames_meshio physics GTest::gtest test_frames_meshio.cpp)
target_compile_definitions(test_frames_meshio PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>"
  FLOTSAM_PYTHON3="${FLOTSAM_PYTHON3}" FLOTSAM_CHECK_FRAMES="${CMAKE_CURRENT_SOURCE_DIR}/check_frames.py")
add_dependencies(test_frames_meshio flotsam)
# flotsam sweep: the collected table on a hand-written sweep folder whose
# differences are known exactly.
flotsam_add_test(test_sweep_collect unit flotsam::scene test_sweep_collect.cpp)
target_compile_definitions(test_sweep_collect PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
add_dependencies(test_sweep_collect flotsam)
# flotsam sweep end to end: the same table locally, through GNU parallel and
# as a Slurm array on a single-node cluster the test starts (as root); a
# stopped sweep resumed; bad --vary values. Seconds each (Slurm's ~10 s).
flotsam_add_test(test_sweep regression flotsam::scene test_sweep.cpp)
target_compile_definitions(test_sweep PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>"
  FLOTSAM_SLURM_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/single_node_slurm.sh")
add_dependencies(test_sweep flotsam)
# bench/versus_reference.sh against a stand-in reference whose timings are
# known, and its exit 2 without one. Seconds (two short runs of ours).
flotsam_add_test(test_versus_reference regression GTest::gtest test_versus_reference.cpp)
target_compile_definitions(test_versus_reference PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>"
  FLOTSAM_VERSUS_SCRIPT="${PROJECT_SOURCE_DIR}/bench/versus_reference.sh")
add_dependencies(test_versus_reference flotsam)
# --checkpoint-every and --resume, the program run as a child and stopped by SIGTERM.
flotsam_add_test(test_checkpoint regression flotsam::scene test_checkpoint.cpp)
target_compile_definitions(test_checkpoint PRIVATE FLOTSAM_EXE="$<TARGET_FILE:flotsam>")
add_dependencies(test_checkpoint flotsam)

# SPHERIC test 2 (the MARIN dam break with a box) against the experiment's
# record, coarse (r = 25 mm) and short (0.6 s; about 1 s). Known defect
# (README, "Known defects"): the front arrives 27-50 ms late.
flotsam_add_test_with_known_defects(test_spheric_test2 physics flotsam::scene
  "SphericTest2.FrontArrivesWithinTheProbesReachOfTheExperiment" test_spheric_test2.cpp)
target_compile_definitions(test_spheric_test2 PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets"
  FLOTSAM_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")

# The rooms of cli/ include only downward (app → run → world → scene, output
# below them all); milliseconds, no build needed.
add_test(NAME Layout.CliRoomsIncludeOnlyDownward
         COMMAND ${CMAKE_COMMAND} -DCLI=${PROJECT_SOURCE_DIR}/cli -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake)
set_tests_properties(Layout.CliRoomsIncludeOnlyDownward PROPERTIES LABELS unit)
