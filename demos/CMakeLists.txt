# Short programs a user would copy; each runs a scene from assets/scenes.
add_executable(dam_break dam_break.cpp)
target_link_libraries(dam_break PRIVATE flotsam::scene)
target_compile_definitions(dam_break PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
set_target_properties(dam_break PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
flotsam_set_warnings(dam_break)

add_executable(buoyancy buoyancy.cpp)
target_link_libraries(buoyancy PRIVATE flotsam::scene)
target_compile_definitions(buoyancy PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
set_target_properties(buoyancy PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
flotsam_set_warnings(buoyancy)

# The README's embedding example, verbatim; run as a test.
add_executable(embed_bullet embed_bullet.cpp)
target_link_libraries(embed_bullet PRIVATE flotsam::coupling)
set_target_properties(embed_bullet PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
flotsam_set_warnings(embed_bullet)

add_executable(splash splash.cpp)
target_link_libraries(splash PRIVATE flotsam::scene)
target_compile_definitions(splash PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
set_target_properties(splash PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
flotsam_set_warnings(splash)
