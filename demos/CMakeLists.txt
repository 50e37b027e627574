# Short programs a user would copy. flotsam_add_demo(name library): one
# source file, the scene folder known as FLOTSAM_ASSETS_DIR, output in bin/.
function(flotsam_add_demo name library)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${library})
  target_compile_definitions(${name} PRIVATE FLOTSAM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  flotsam_set_warnings(${name})
endfunction()

flotsam_add_demo(buoyancy flotsam::scene)
flotsam_add_demo(splash flotsam::scene)
flotsam_add_demo(dam_break flotsam::scene)
# A tank in one call, bodies starting in the water, surface and velocity queries.
flotsam_add_demo(tank flotsam::coupling)
# The README's embedding example, verbatim; run as a test.
flotsam_add_demo(embed flotsam::coupling)
# The fluid's loops on a game engine's own job system (flotsam::TaskSystem).
flotsam_add_demo(embed_tasks flotsam::coupling)
