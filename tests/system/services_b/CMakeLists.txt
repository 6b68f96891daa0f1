# Control-side services: the supervisor's w(k) equals the in-process runner's,
# and uvms-supervisor + uvmsctl as real processes.
add_executable(uvms_services_b_test planner_test.cpp ctl_test.cpp)
target_link_libraries(uvms_services_b_test PRIVATE uvms::supervisor_core uvms::conversions uvms::runtime
                      uvms::config uvms::sim nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(uvms_services_b_test PRIVATE
  UVMS_PAPER_SCENARIO="${PROJECT_SOURCE_DIR}/config/paper.json"
  UVMSCTL_EXE="$<TARGET_FILE:uvmsctl>"
  UVMS_SUPERVISOR_EXE="$<TARGET_FILE:uvms-supervisor>")
add_dependencies(uvms_services_b_test uvmsctl uvms-supervisor)
uvms_set_warnings(uvms_services_b_test)
gtest_discover_tests(uvms_services_b_test PROPERTIES TIMEOUT 30 LABELS system)
# The product's own profiles (the copy with a larger uvms.request max_samples that used to be
# written here at configure time is gone: the profile itself was fixed, and a configure-time
# copy went stale whenever config/qos changed).
target_compile_definitions(uvms_services_b_test PRIVATE
  UVMS_B_QOS_FILE="${PROJECT_SOURCE_DIR}/config/qos/shm_udp.xml")
