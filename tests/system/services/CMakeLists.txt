# Single services as real processes: uvms-plant, uvms-reference and uvms-disturbance beside
# a small command/request peer standing in for the MPC service and uvmsctl (which the
# reliability tests also use as a hostile publisher), and uvms-supervisor driven by uvmsctl.
add_executable(uvms_test_peer peer.cpp)
target_link_libraries(uvms_test_peer PRIVATE uvms::runtime uvms::conversions CLI11::CLI11)
uvms_set_warnings(uvms_test_peer)

add_executable(uvms_test_service_processes service_processes_test.cpp)
target_link_libraries(uvms_test_service_processes PRIVATE uvms::test_support GTest::gtest_main
                      nlohmann_json::nlohmann_json)
target_compile_definitions(uvms_test_service_processes PRIVATE
  UVMS_PLANT_EXE="$<TARGET_FILE:uvms-plant>"
  UVMS_REFERENCE_EXE="$<TARGET_FILE:uvms-reference>"
  UVMS_DISTURBANCE_EXE="$<TARGET_FILE:uvms-disturbance>"
  UVMS_FUZZY_EXE="$<TARGET_FILE:uvms-fuzzy>"
  UVMS_MPC_EXE="$<TARGET_FILE:uvms-mpc>"
  UVMS_PEER_EXE="$<TARGET_FILE:uvms_test_peer>"
  UVMS_QOS_DIR="${UVMS_QOS_DIR}")
add_dependencies(uvms_test_service_processes uvms-plant uvms-reference uvms-disturbance uvms-fuzzy
                 uvms-mpc uvms_test_peer)
uvms_set_warnings(uvms_test_service_processes)
uvms_discover_tests(uvms_test_service_processes PROPERTIES TIMEOUT 30 LABELS "system;services")

add_executable(uvms_test_supervisor_ctl supervisor_ctl_test.cpp)
target_link_libraries(uvms_test_supervisor_ctl PRIVATE uvms::conversions uvms::runtime
                      uvms::test_support nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(uvms_test_supervisor_ctl PRIVATE
  UVMS_PAPER_SCENARIO="${PROJECT_SOURCE_DIR}/config/paper.json"
  UVMSCTL_EXE="$<TARGET_FILE:uvmsctl>"
  UVMS_SUPERVISOR_EXE="$<TARGET_FILE:uvms-supervisor>"
  UVMS_CTL_QOS_FILE="${PROJECT_SOURCE_DIR}/config/qos/shm_udp.xml")
add_dependencies(uvms_test_supervisor_ctl uvmsctl uvms-supervisor)
uvms_set_warnings(uvms_test_supervisor_ctl)
uvms_discover_tests(uvms_test_supervisor_ctl PROPERTIES TIMEOUT 30 LABELS "system;services")
