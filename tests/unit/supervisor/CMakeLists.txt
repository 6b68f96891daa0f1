# The supervisor's pure parts: the mode planner (w(k) equals the in-process runner's) and the
# health table.
add_executable(uvms_test_supervisor planner_test.cpp health_test.cpp)
target_link_libraries(uvms_test_supervisor PRIVATE uvms::supervisor_core uvms::conversions
                      uvms::config uvms::sim GTest::gtest_main)
target_compile_definitions(uvms_test_supervisor PRIVATE
  UVMS_PAPER_SCENARIO="${PROJECT_SOURCE_DIR}/config/paper.json")
uvms_set_warnings(uvms_test_supervisor)
uvms_discover_tests(uvms_test_supervisor PROPERTIES TIMEOUT 30 LABELS "unit;supervisor")
