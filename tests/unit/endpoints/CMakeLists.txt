# The runtime's DDS endpoints in one process: inboxes, readers, IDL <-> Eigen conversions and
# the participant-id claim.
add_executable(uvms_test_endpoints endpoints_test.cpp)
target_link_libraries(uvms_test_endpoints PRIVATE uvms::runtime uvms::conversions uvms::test_support
                      GTest::gtest_main)
target_compile_definitions(uvms_test_endpoints PRIVATE UVMS_QOS_DIR="${UVMS_QOS_DIR}")
uvms_set_warnings(uvms_test_endpoints)
uvms_discover_tests(uvms_test_endpoints PROPERTIES TIMEOUT 60 LABELS "unit;dds")
