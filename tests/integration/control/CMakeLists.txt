# Closed-loop tests of the controller cores against the true plant, in one process (no DDS).
add_executable(uvms_test_control_loop control_loop_test.cpp)
target_link_libraries(uvms_test_control_loop PRIVATE uvms::rmpf uvms::plant GTest::gtest_main)
uvms_set_warnings(uvms_test_control_loop)
uvms_discover_tests(uvms_test_control_loop LABELS "integration")
