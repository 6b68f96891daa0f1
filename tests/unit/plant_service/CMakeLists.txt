# The plant service's safety law: input guard and fail-safe hold.
add_executable(uvms_test_plant_service safety_test.cpp)
target_link_libraries(uvms_test_plant_service PRIVATE uvms::plant_step GTest::gtest_main)
uvms_set_warnings(uvms_test_plant_service)
uvms_discover_tests(uvms_test_plant_service PROPERTIES TIMEOUT 30 LABELS "unit;plant")
