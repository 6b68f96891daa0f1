# Control-side services (engineer B): the supervisor's w(k) equals the in-process runner's,
# and uvms-supervisor + uvmsctl as real processes.
add_executable(uvms_services_b_test planner_test.cpp ctl_test.cpp)
target_link_libraries(uvms_services_b_test PRIVATE uvms::supervisor_core uvms::svc_kit
                      uvms::config uvms::sim nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(uvms_services_b_test PRIVATE
  UVMS_PAPER_SCENARIO="${PROJECT_SOURCE_DIR}/config/paper.json"
  UVMSCTL_EXE="$<TARGET_FILE:uvmsctl>"
  UVMS_SUPERVISOR_EXE="$<TARGET_FILE:uvms-supervisor>")
add_dependencies(uvms_services_b_test uvmsctl uvms-supervisor)
uvms_set_warnings(uvms_services_b_test)
gtest_discover_tests(uvms_services_b_test PROPERTIES TIMEOUT 30 LABELS system)
# Work-around, reported to the lead: config/qos's uvms.request profile sets max_samples 64
# < max_instances 8 * max_samples_per_instance 64, which Fast DDS 2.9 refuses for every
# request/ack endpoint. The tests run on a copy with max_samples 512 (no-op once fixed).
file(READ ${PROJECT_SOURCE_DIR}/config/qos/profiles.xml UVMS_B_QOS)
string(REPLACE "<max_samples>64</max_samples>\n          <max_instances>8</max_instances>"
               "<max_samples>512</max_samples>\n          <max_instances>8</max_instances>"
               UVMS_B_QOS "${UVMS_B_QOS}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/profiles.xml "${UVMS_B_QOS}")
target_compile_definitions(uvms_services_b_test PRIVATE
  UVMS_B_QOS_FILE="${CMAKE_CURRENT_BINARY_DIR}/profiles.xml")
