# Installs the build BUILD into a temporary prefix, then configures, builds
# and runs tests/install/ (a project that only calls find_package(Flotsam))
# against it: the README's example, the task-system example and a scene file
# loaded into the game's own world. Fails on any step.
#   cmake -DBUILD=... -DSOURCE=... -DWORK=... -DSCENE=... -P check_install.cmake
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
function(step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message(STATUS "${ARGN}\n${out}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()
step(${CMAKE_COMMAND} --install "${BUILD}" --prefix "${WORK}/prefix")
step(${CMAKE_COMMAND} -S "${SOURCE}/tests/install" -B "${WORK}/build" -G Ninja
     -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${WORK}/prefix
     -DFLOTSAM_DEMOS=${SOURCE}/demos)
step(${CMAKE_COMMAND} --build "${WORK}/build")
step("${WORK}/build/embed")
step("${WORK}/build/embed_tasks")
step("${WORK}/build/scene_in_game" "${SCENE}")
file(REMOVE_RECURSE "${WORK}")
