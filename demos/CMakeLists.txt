# Short programs a user would copy; each runs a scene from assets/scenes.
add_executable(dam_break dam_break.cpp)
target_link_libraries(dam_break PRIVATE flotsam::scene)
target_compile_definitions(dam_break PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
set_target_properties(dam_break PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
flotsam_set_warnings(dam_break)
