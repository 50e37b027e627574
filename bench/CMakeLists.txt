# Benchmarks of the fluid core. Results go under bench/results/<machine>/;
# see bench/README.md.

# Micro benchmarks (Google Benchmark): neighbour search and one WCSPH step.
add_executable(bench_micro bench_micro.cpp)
target_link_libraries(bench_micro PRIVATE flotsam::fluid benchmark::benchmark OpenMP::OpenMP_CXX)
# The neighbour search is the core's own: its header is read from src/.
target_include_directories(bench_micro PRIVATE ${PROJECT_SOURCE_DIR}/src)
flotsam_set_warnings(bench_micro)

# Macro benchmark: the dam break scene run to a simulated duration, repeated.
add_executable(bench_dam_break bench_dam_break.cpp)
target_link_libraries(bench_dam_break PRIVATE flotsam::fluid OpenMP::OpenMP_CXX)
flotsam_set_warnings(bench_dam_break)

# Real time in a game loop: a tank with five floating crates at 60 Hz, the
# distribution of wall time per frame, and the largest count that holds it.
add_executable(bench_realtime bench_realtime.cpp)
target_link_libraries(bench_realtime PRIVATE flotsam::coupling)
flotsam_set_warnings(bench_realtime)

# Start-up cost of a mesh body on ~100k-triangle meshes built in memory:
# edge census, mass properties, query hierarchy, boundary sampling.
add_executable(bench_mesh_sampling bench_mesh_sampling.cpp)
target_link_libraries(bench_mesh_sampling PRIVATE flotsam::coupling)
flotsam_set_warnings(bench_mesh_sampling)

# Performance: the reference dam break against SPlisHSPlasH's published
# figures, cost and memory per particle from 10k to 1M particles and 1 against
# N threads, and the coupling's share with 20 floating bricks; every case in a
# child process of its own so that each peak RSS is that case's.
# bench/performance.sh runs it and plots the scaling.
# perf_harness.* runs the cases and formats; one file per part.
add_executable(bench_performance bench_performance.cpp perf_harness.cpp perf_reference.cpp perf_scaling.cpp
  perf_coupling.cpp)
target_link_libraries(bench_performance PRIVATE flotsam::scene)
target_compile_definitions(bench_performance PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
flotsam_set_warnings(bench_performance)
