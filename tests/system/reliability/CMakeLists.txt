# Reliability: fail-safe hold, restarts and hostile input (docs/reliability.md). The
# multi-process tests share the CPU lock with the other whole-loop tests.
add_executable(uvms_reliability_test reliability_test.cpp restart_test.cpp)
target_link_libraries(uvms_reliability_test PRIVATE uvms::runtime uvms::conversions uvms::test_support nlohmann_json::nlohmann_json
  GTest::gtest_main)
target_compile_definitions(uvms_reliability_test PRIVATE
  UVMS_BIN_DIR="$<TARGET_FILE_DIR:uvms-plant>"
  UVMS_PEER_EXE="$<TARGET_FILE:uvms_test_peer>"
  UVMS_PAPER_JSON="${PROJECT_SOURCE_DIR}/config/paper.json"
  UVMS_QOS_DIR="${PROJECT_SOURCE_DIR}/config/qos"
  UVMS_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work")
if(TARGET uvmsctl)  # built by the default target; the late-tool check needs it
  target_compile_definitions(uvms_reliability_test PRIVATE UVMS_CTL="$<TARGET_FILE:uvmsctl>")
endif()
add_dependencies(uvms_reliability_test uvms-plant uvms-reference uvms-disturbance uvms-mpc
  uvms-fuzzy uvms-supervisor uvms_test_peer)
uvms_set_warnings(uvms_reliability_test)
# The hostile flood alone: it loads both cores by design (8 processes and ~2000 garbage
# samples a second), and beside another heavy test it measured the machine, not the product
# (docs/reliability.md, "Open points"). Discovered twice, split by filter.
gtest_discover_tests(uvms_reliability_test TEST_FILTER "-*HostileFlood*" PROPERTIES
  TIMEOUT 120 RESOURCE_LOCK uvms_cpu LABELS "system;reliability")
gtest_discover_tests(uvms_reliability_test TEST_FILTER "*HostileFlood*" PROPERTIES
  TIMEOUT 150 RUN_SERIAL TRUE LABELS "system;reliability")
# The supervisor restart again over SHM + UDP (the default profile): the restarted
# instance must take a fresh participant id (harness.hpp, shortLeaseQos; the runs above
# use UDP only).
gtest_discover_tests(uvms_reliability_test TEST_FILTER "*SupervisorRestart*" TEST_PREFIX "shm."
  PROPERTIES ENVIRONMENT "UVMS_TEST_RESTART_QOS=shm_udp.xml" TIMEOUT 120
  RESOURCE_LOCK uvms_cpu LABELS "system;reliability")
