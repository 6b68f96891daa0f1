add_executable(uvms_test_stats log_histogram_test.cpp)
target_link_libraries(uvms_test_stats PRIVATE uvms::loop_stats GTest::gtest_main)
uvms_set_warnings(uvms_test_stats)
uvms_discover_tests(uvms_test_stats LABELS "unit;stats")
