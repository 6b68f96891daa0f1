# Fuzzy engine and compensator. fuzzylite is linked here only as an independent oracle.
include(UvmsFuzzylite)
add_executable(uvms_test_fuzzy
  fuzzy_engine_test.cpp
  fuzzy_oracle_test.cpp
  fuzzy_compensator_test.cpp)
target_link_libraries(uvms_test_fuzzy PRIVATE uvms::fuzzy PkgConfig::fuzzylite GTest::gtest_main)
uvms_set_warnings(uvms_test_fuzzy)
uvms_discover_tests(uvms_test_fuzzy LABELS "unit;fuzzy")
