# The rule set of each IDL type and the scenario's physical ranges (no DDS).
add_executable(uvms_test_conversions rules_test.cpp)
target_link_libraries(uvms_test_conversions PRIVATE uvms::conversions GTest::gtest_main)
uvms_set_warnings(uvms_test_conversions)
uvms_discover_tests(uvms_test_conversions PROPERTIES TIMEOUT 30 LABELS "unit;conversions")
