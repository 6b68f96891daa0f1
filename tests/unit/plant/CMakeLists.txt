add_executable(uvms_test_plant model_test.cpp plant_test.cpp)
target_link_libraries(uvms_test_plant PRIVATE uvms::plant GTest::gtest_main)
uvms_set_warnings(uvms_test_plant)
uvms_discover_tests(uvms_test_plant LABELS "unit;plant")
