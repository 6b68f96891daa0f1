# Multi-process system tests of the distributed loop: uvms-launch runs the recorder and the
# six services for real. Serialised (RESOURCE_LOCK): they would fight for the 2 cores.
add_executable(uvms_lockstep_system_test lockstep_system_test.cpp)
target_link_libraries(uvms_lockstep_system_test PRIVATE uvms::test_support uvms::sim uvms::config uvms::io
  nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(uvms_lockstep_system_test PRIVATE
  UVMS_LAUNCH="$<TARGET_FILE:uvms-launch>"
  UVMS_PLANT="$<TARGET_FILE:uvms-plant>"
  UVMS_PAPER_JSON="${PROJECT_SOURCE_DIR}/config/paper.json"
  UVMS_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work")
set(_uvms_lockstep_deps uvms-launch uvms-recorder uvms-plant uvms-reference uvms-disturbance
  uvms-mpc uvms-fuzzy uvms-supervisor)
if(TARGET uvmsctl)
  target_compile_definitions(uvms_lockstep_system_test PRIVATE UVMS_CTL="$<TARGET_FILE:uvmsctl>")
  list(APPEND _uvms_lockstep_deps uvmsctl)
endif()
add_dependencies(uvms_lockstep_system_test ${_uvms_lockstep_deps})
uvms_set_warnings(uvms_lockstep_system_test)
uvms_discover_tests(uvms_lockstep_system_test PROPERTIES
  TIMEOUT 1500 RESOURCE_LOCK uvms_cpu LABELS "system;lockstep")
