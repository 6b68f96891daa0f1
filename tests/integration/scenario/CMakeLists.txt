add_executable(uvms_test_scenario scenario_test.cpp cli_test.cpp)
target_link_libraries(uvms_test_scenario PRIVATE uvms::sim uvms::config uvms::io
  nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(uvms_test_scenario PRIVATE
  UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" UVMS_SIM_EXE="$<TARGET_FILE:uvms-sim>")
add_dependencies(uvms_test_scenario uvms-sim)
uvms_set_warnings(uvms_test_scenario)
uvms_discover_tests(uvms_test_scenario LABELS "integration")

# Separate binary: it replaces the global operator new to count allocations.
add_executable(uvms_test_scenario_alloc alloc_test.cpp)
target_link_libraries(uvms_test_scenario_alloc PRIVATE uvms::sim uvms::config GTest::gtest_main)
target_compile_definitions(uvms_test_scenario_alloc PRIVATE UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
uvms_set_warnings(uvms_test_scenario_alloc)
uvms_discover_tests(uvms_test_scenario_alloc LABELS "integration")
