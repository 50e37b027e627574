# flotsam::scene — the scene-file reader, the run loop and its writers, shared
# by the `flotsam` program, the demos, the tests and the benchmarks.
# The rooms, each knowing only those below it: app/ (the program, below)
# → run/ → world/ → scene/, and output/ below them all (points, meshes and
# pixels; never a scene or a body). tests/cli/test_layering checks the arrows.
add_library(flotsam_scene STATIC
  # scene/: a scene file → a validated Scene (the JSON stays here)
  scene/body_reader.cpp
  scene/json_reader.cpp
  scene/load_scene.cpp
  scene/probe_reader.cpp
  scene/scene_limits.cpp
  scene/scene_meshes.cpp
  scene/scene_overrides.cpp
  scene/scene_reader.cpp
  # world/: a Scene → the fluid world and the Bullet world
  world/archimedes.cpp
  world/body_meshes.cpp
  world/bullet_bodies.cpp
  world/world_builder.cpp
  # run/: the run loop and what a run writes where
  run/checkpoint.cpp
  run/csv_rows.cpp
  run/divergence.cpp
  run/frame_outputs.cpp
  run/output_folder.cpp
  run/progress.cpp
  run/run_outputs.cpp
  run/runner.cpp
  run/step_totals.cpp
  run/viewer_outputs.cpp
  # output/: the formats
  output/bitmap_font.cpp
  output/html_viewer.cpp
  output/number_format.cpp
  output/obj_writer.cpp
  output/output_files.cpp
  output/ply_writer.cpp
  output/png_writer.cpp
  output/preview_renderer.cpp
  output/vtk_writer.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp)
# view.html's HTML, CSS and JS are files of their own (output/viewer/),
# made into viewer_page.cpp's literals at build time.
set(flotsam_viewer ${CMAKE_CURRENT_SOURCE_DIR}/output/viewer)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp
  COMMAND ${CMAKE_COMMAND} -DVIEWER=${flotsam_viewer} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp
          -P ${flotsam_viewer}/embed_viewer.cmake
  DEPENDS ${flotsam_viewer}/view_head.html ${flotsam_viewer}/view.css ${flotsam_viewer}/view.js
          ${flotsam_viewer}/embed_viewer.cmake
  COMMENT "Embedding view.html's page files")
add_library(flotsam::scene ALIAS flotsam_scene)
set_target_properties(flotsam_scene PROPERTIES EXPORT_NAME scene)
target_include_directories(flotsam_scene
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The core's FLOTSAM_ASSERT (src/invariants.h), as the coupling shares it;
# never the core's state or solvers.
target_include_directories(flotsam_scene PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_features(flotsam_scene PUBLIC cxx_std_20)
# The JSON library stays private: the public headers speak in Scene structs.
target_link_libraries(flotsam_scene
  PUBLIC flotsam::fluid flotsam::coupling
  PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB)
flotsam_set_warnings(flotsam_scene)

# The surface reconstruction: OpenVDB only in a module of its own that
# output/surface/surface_loader.cpp opens on the first --surface frame (linked into the
# program, OpenVDB and its libraries cost every run 0.2 s of start-up and
# 29 MB). Without OpenVDB there is no module and --surface is refused.
add_library(flotsam_surface STATIC output/surface/surface_loader.cpp)
target_include_directories(flotsam_surface PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}> PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(flotsam_surface PROPERTIES EXPORT_NAME surface)
target_link_libraries(flotsam_surface PUBLIC flotsam::fluid PRIVATE ${CMAKE_DL_LIBS})
target_compile_features(flotsam_surface PUBLIC cxx_std_20)
flotsam_set_warnings(flotsam_surface)
if(OpenVDB_FOUND)
  add_library(flotsam_surface_vdb MODULE output/surface/surface_mesh.cpp)
  # The core's headers and settings (Real, Vec3), not its library.
  target_include_directories(flotsam_surface_vdb PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/include $<TARGET_PROPERTY:flotsam_fluid,INTERFACE_INCLUDE_DIRECTORIES>)
  target_compile_definitions(flotsam_surface_vdb PRIVATE
    $<TARGET_PROPERTY:flotsam_fluid,INTERFACE_COMPILE_DEFINITIONS>)
  target_link_libraries(flotsam_surface_vdb PRIVATE OpenVDB::openvdb Eigen3::Eigen)
  target_compile_features(flotsam_surface_vdb PRIVATE cxx_std_20)
  set_target_properties(flotsam_surface_vdb PROPERTIES
    PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  flotsam_set_warnings(flotsam_surface_vdb)
  include(GNUInstallDirs)
  file(RELATIVE_PATH surface_module_installed ${CMAKE_INSTALL_FULL_BINDIR}
       ${CMAKE_INSTALL_FULL_LIBDIR}/flotsam)
  target_compile_definitions(flotsam_surface PRIVATE
    FLOTSAM_SURFACE_MODULE="$<TARGET_FILE_NAME:flotsam_surface_vdb>"
    FLOTSAM_SURFACE_MODULE_INSTALLED="${surface_module_installed}"
    FLOTSAM_SURFACE_MODULE_BUILT="$<TARGET_FILE:flotsam_surface_vdb>")
  add_dependencies(flotsam_surface flotsam_surface_vdb)
  install(TARGETS flotsam_surface_vdb LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/flotsam)
endif()
target_link_libraries(flotsam_scene PUBLIC flotsam_surface)

# app/: the `flotsam` program: its options, signals and exit codes, and sweeps.
add_executable(flotsam app/main.cpp app/command_line.cpp app/options.cpp app/signals.cpp app/sweep/sweep.cpp
  app/sweep/sweep_args.cpp app/sweep/sweep_collect.cpp app/sweep/sweep_manifest.cpp app/sweep/sweep_plot.cpp app/sweep/sweep_process.cpp
  app/sweep/sweep_runs.cpp)
# The core's FLOTSAM_ASSERT (src/invariants.h) too.
target_include_directories(flotsam PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(flotsam PRIVATE flotsam::scene nlohmann_json::nlohmann_json)
target_compile_definitions(flotsam PRIVATE FLOTSAM_VERSION="${PROJECT_VERSION}")
# checkpoint.bin names the build that wrote it (run/checkpoint.cpp).
target_compile_definitions(flotsam_scene PRIVATE FLOTSAM_VERSION="${PROJECT_VERSION}")
# The libraries may be shared (FindOpenVDB turns BUILD_SHARED_LIBS on): the
# installed program finds them beside it, without ldconfig.
file(RELATIVE_PATH flotsam_bin_to_lib ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
set_target_properties(flotsam PROPERTIES
  OUTPUT_NAME flotsam
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin
  INSTALL_RPATH "$ORIGIN/${flotsam_bin_to_lib}")
flotsam_set_warnings(flotsam)

if(FLOTSAM_PYTHON)
  # The module is a shared object: the libraries it links are position
  # independent, as the core's and the coupling's are.
  set_target_properties(flotsam_scene flotsam_surface PROPERTIES POSITION_INDEPENDENT_CODE ON)
  add_subdirectory(python)
endif()
