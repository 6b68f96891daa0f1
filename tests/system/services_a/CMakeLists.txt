# Smoke tests of uvms-plant, uvms-reference and uvms-disturbance as real processes, with a
# small command/request peer standing in for the MPC service and uvmsctl.
add_executable(uvms_services_a_peer peer.cpp)
target_link_libraries(uvms_services_a_peer PRIVATE uvms::runtime uvms::conversions CLI11::CLI11)
uvms_set_warnings(uvms_services_a_peer)

add_executable(uvms_services_a_test services_a_test.cpp)
target_link_libraries(uvms_services_a_test PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(uvms_services_a_test PRIVATE
  UVMS_PLANT_EXE="$<TARGET_FILE:uvms-plant>"
  UVMS_REFERENCE_EXE="$<TARGET_FILE:uvms-reference>"
  UVMS_DISTURBANCE_EXE="$<TARGET_FILE:uvms-disturbance>"
  UVMS_PEER_EXE="$<TARGET_FILE:uvms_services_a_peer>"
  UVMS_QOS_DIR="${UVMS_QOS_DIR}")
add_dependencies(uvms_services_a_test uvms-plant uvms-reference uvms-disturbance uvms_services_a_peer)
uvms_set_warnings(uvms_services_a_test)
gtest_discover_tests(uvms_services_a_test PROPERTIES TIMEOUT 30 LABELS "system;services")
