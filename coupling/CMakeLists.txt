add_library(flotsam_coupling
  src/fluid_coupling.cpp
  src/shape_sampling.cpp
  src/static_walls.cpp
)
add_library(flotsam::coupling ALIAS flotsam_coupling)
set_target_properties(flotsam_coupling PROPERTIES EXPORT_NAME coupling POSITION_INDEPENDENT_CODE ON)
target_include_directories(flotsam_coupling PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(flotsam_coupling PUBLIC flotsam::fluid Bullet::Bullet)
flotsam_set_warnings(flotsam_coupling)
