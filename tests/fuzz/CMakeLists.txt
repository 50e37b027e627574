# libFuzzer targets (FLOTSAM_FUZZ=ON, clang only): fuzz_scene (scene text
# and --set strings) and fuzz_mesh (mesh files). Every target of the project
# is then instrumented for coverage and built with ASan and UBSan
# (FlotsamWarnings.cmake). The seed corpus is corpus/scene and corpus/mesh;
# .ci/run replays it and fuzzes each target for a minute.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FLOTSAM_FUZZ needs clang's libFuzzer: configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()

function(flotsam_add_fuzzer name)
  add_executable(${name} ${ARGN})
  flotsam_set_warnings(${name})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

flotsam_add_fuzzer(fuzz_scene fuzz_scene.cpp)
target_link_libraries(fuzz_scene PRIVATE flotsam::scene)
target_compile_definitions(fuzz_scene PRIVATE FLOTSAM_SCENES_DIR="${PROJECT_SOURCE_DIR}/assets/scenes")

flotsam_add_fuzzer(fuzz_mesh fuzz_mesh.cpp)
target_link_libraries(fuzz_mesh PRIVATE flotsam::coupling)

# Writes the mesh reproducers of tests/coupling/broken_meshes.h into
# corpus/mesh, each with its extension byte first (not run by CI: the files
# are committed).
add_executable(make_mesh_corpus make_mesh_corpus.cpp)
target_include_directories(make_mesh_corpus PRIVATE ${PROJECT_SOURCE_DIR}/tests/coupling)
target_compile_features(make_mesh_corpus PRIVATE cxx_std_20)
