# The compensator service's step (pure, no DDS): what it learns from mpc's commands.
add_executable(uvms_test_fuzzy_service fuzzy_step_test.cpp)
target_link_libraries(uvms_test_fuzzy_service PRIVATE uvms::fuzzy_step GTest::gtest_main)
target_compile_definitions(uvms_test_fuzzy_service PRIVATE UVMS_PAPER_JSON="${PROJECT_SOURCE_DIR}/config/paper.json")
uvms_set_warnings(uvms_test_fuzzy_service)
uvms_discover_tests(uvms_test_fuzzy_service PROPERTIES TIMEOUT 30 LABELS "unit;fuzzy")
