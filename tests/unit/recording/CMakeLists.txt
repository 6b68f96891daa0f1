add_executable(uvms_test_recording joiner_test.cpp)
target_link_libraries(uvms_test_recording PRIVATE uvms::recording GTest::gtest_main)
uvms_set_warnings(uvms_test_recording)
uvms_discover_tests(uvms_test_recording LABELS "unit;recording")
