# flotsam::scene — the scene-file reader, the run loop and its writers, shared
# by the `flotsam` program, the demos, the tests and the benchmarks.
add_library(flotsam_scene STATIC
  archimedes.cpp
  body_reader.cpp
  json_reader.cpp
  number_format.cpp
  output_files.cpp
  png_writer.cpp
  preview_renderer.cpp
  progress.cpp
  run_outputs.cpp
  runner.cpp
  scene.cpp
  scene_bodies.cpp
  scene_limits.cpp
  scene_meshes.cpp
  scene_overrides.cpp
  scene_reader.cpp
  vtk_writer.cpp
  world_builder.cpp)
add_library(flotsam::scene ALIAS flotsam_scene)
target_include_directories(flotsam_scene
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(flotsam_scene PUBLIC cxx_std_20)
# The JSON library stays private: the public headers speak in Scene structs.
target_link_libraries(flotsam_scene
  PUBLIC flotsam::fluid
  PRIVATE flotsam::coupling
  PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB OpenMP::OpenMP_CXX)
flotsam_set_warnings(flotsam_scene)

add_executable(flotsam main.cpp command_line.cpp omp_wait_policy.cpp signals.cpp sweep.cpp
  sweep_collect.cpp sweep_process.cpp)
target_include_directories(flotsam PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flotsam PRIVATE flotsam::scene nlohmann_json::nlohmann_json)
target_compile_definitions(flotsam PRIVATE FLOTSAM_VERSION="${PROJECT_VERSION}")
set_target_properties(flotsam PROPERTIES
  OUTPUT_NAME flotsam
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
flotsam_set_warnings(flotsam)
