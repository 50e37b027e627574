# The README's embedding example: quoted verbatim, and it runs to the end.
add_test(NAME Readme.QuotesTheEmbeddingExampleVerbatim
         COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
                 -DSOURCE=${PROJECT_SOURCE_DIR}/demos/embed.cpp
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_readme_example.cmake)
set_tests_properties(Readme.QuotesTheEmbeddingExampleVerbatim PROPERTIES LABELS unit)
if(TARGET embed)
  add_test(NAME Demo.EmbedRunsToTheEnd COMMAND embed)
  set_tests_properties(Demo.EmbedRunsToTheEnd PROPERTIES LABELS physics
                       ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endif()
if(TARGET embed_tasks)
  add_test(NAME Demo.EmbedTasksRunsToTheEnd COMMAND embed_tasks)
  set_tests_properties(Demo.EmbedTasksRunsToTheEnd PROPERTIES LABELS physics)
endif()
if(TARGET tank)
  add_test(NAME Demo.TankRunsToTheEnd COMMAND tank)
  set_tests_properties(Demo.TankRunsToTheEnd PROPERTIES LABELS physics
                       ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endif()
