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
uvms_discover_tests(uvms_reliability_test TEST_FILTER "-*HostileFlood*" PROPERTIES
  TIMEOUT 120 RESOURCE_LOCK uvms_cpu LABELS "system;reliability")
uvms_discover_tests(uvms_reliability_test TEST_FILTER "*HostileFlood*" PROPERTIES
  TIMEOUT 150 RUN_SERIAL TRUE LABELS "system;reliability")
# The supervisor restart again over SHM + UDP (the default profile): the restarted
# instance must take a fresh participant id (harness.hpp, shortLeaseQos; the runs above
# use UDP only).
uvms_discover_tests(uvms_reliability_test TEST_FILTER "*SupervisorRestart*" TEST_PREFIX "shm."
  PROPERTIES ENVIRONMENT "UVMS_TEST_RESTART_QOS=shm_udp.xml" TIMEOUT 120
  RESOURCE_LOCK uvms_cpu LABELS "system;reliability")


# A whole real-time loop of real processes with the recorder, one test source each; slow.
function(uvms_reliability_loop_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE uvms::runtime uvms::conversions uvms::io uvms::test_support nlohmann_json::nlohmann_json
    GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ${ARGN}
    UVMS_BIN_DIR="$<TARGET_FILE_DIR:uvms-plant>"
    UVMS_PAPER_JSON="${PROJECT_SOURCE_DIR}/config/paper.json"
    UVMS_QOS_DIR="${PROJECT_SOURCE_DIR}/config/qos"
    UVMS_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work")
  add_dependencies(${name} uvms-plant uvms-reference uvms-disturbance uvms-mpc uvms-fuzzy uvms-supervisor
    uvms-recorder)
  uvms_set_warnings(${name})
  uvms_discover_tests(${name} PROPERTIES TIMEOUT 400 RESOURCE_LOCK uvms_cpu LABELS "system;reliability;slow")
endfunction()

# The hostile publisher (hostile.cpp): 10 000 bad samples of every kind on every input topic.
add_executable(uvms_reliability_hostile hostile.cpp)
target_link_libraries(uvms_reliability_hostile PRIVATE uvms::runtime CLI11::CLI11 nlohmann_json::nlohmann_json)
uvms_set_warnings(uvms_reliability_hostile)
uvms_reliability_loop_test(uvms_reliability_hostile_test hostile_test.cpp
  UVMS_HOSTILE_EXE="$<TARGET_FILE:uvms_reliability_hostile>")
add_dependencies(uvms_reliability_hostile_test uvms_reliability_hostile)
# Anti-wind-up across a 5 s SIGSTOP of mpc (stall_test.cpp).
uvms_reliability_loop_test(uvms_reliability_stall_test stall_test.cpp)
# Chaos: uvms-launch restarts each service killed once during a real-time run.
uvms_reliability_loop_test(uvms_reliability_chaos_test chaos_test.cpp UVMS_LAUNCH="$<TARGET_FILE:uvms-launch>")
add_dependencies(uvms_reliability_chaos_test uvms-launch)

# The hostile flood's rejections in LoopStats, HealthStatus, `uvmsctl status` and a few log
# lines per writer (refusal_report_test.cpp).
if(TARGET uvmsctl)
  uvms_reliability_loop_test(uvms_reliability_refusal_test refusal_report_test.cpp
    UVMS_HOSTILE_EXE="$<TARGET_FILE:uvms_reliability_hostile>" UVMS_CTL="$<TARGET_FILE:uvmsctl>")
  add_dependencies(uvms_reliability_refusal_test uvms_reliability_hostile uvmsctl)
endif()
