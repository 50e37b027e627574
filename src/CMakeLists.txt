add_library(flotsam_fluid
  kernels/kernels.cpp
  neighbors/neighbor_search.cpp
  sampling/sampling.cpp
  boundary/akinci2012.cpp
  forces/non_pressure.cpp
  solvers/registry.cpp
  solvers/wcsph.cpp
  solvers/dfsph.cpp
  fluid_world.cpp
)
add_library(flotsam::fluid ALIAS flotsam_fluid)
set_target_properties(flotsam_fluid PROPERTIES EXPORT_NAME fluid POSITION_INDEPENDENT_CODE ON)
target_compile_features(flotsam_fluid PUBLIC cxx_std_20)
target_include_directories(flotsam_fluid PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(flotsam_fluid PUBLIC Eigen3::Eigen PRIVATE OpenMP::OpenMP_CXX)
if(FLOTSAM_DOUBLE)
  target_compile_definitions(flotsam_fluid PUBLIC FLOTSAM_DOUBLE)
endif()
flotsam_set_warnings(flotsam_fluid)
