add_executable(test_coupling test_static_walls.cpp)
target_link_libraries(test_coupling PRIVATE flotsam::coupling GTest::gtest_main)
flotsam_set_warnings(test_coupling)
gtest_discover_tests(test_coupling PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
