# DDS smoke tests: two real processes exchange samples over each QoS file; the
# transient-local status reaches a late joiner; both XML files parse to the same endpoints.
function(uvms_dds_test_exe name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE uvms::runtime CLI11::CLI11)
  uvms_set_warnings(${name})
endfunction()
uvms_dds_test_exe(uvms_dds_smoke_pub smoke_pub.cpp)
uvms_dds_test_exe(uvms_dds_smoke_sub smoke_sub.cpp)
uvms_dds_test_exe(uvms_dds_qos_dump qos_dump.cpp)

add_executable(uvms_dds_system_test dds_system_test.cpp)
target_link_libraries(uvms_dds_system_test PRIVATE uvms::test_support GTest::gtest_main)
target_compile_definitions(uvms_dds_system_test PRIVATE
  UVMS_QOS_DIR="${UVMS_QOS_DIR}"
  UVMS_SMOKE_PUB="$<TARGET_FILE:uvms_dds_smoke_pub>"
  UVMS_SMOKE_SUB="$<TARGET_FILE:uvms_dds_smoke_sub>"
  UVMS_QOS_DUMP="$<TARGET_FILE:uvms_dds_qos_dump>")
add_dependencies(uvms_dds_system_test uvms_dds_smoke_pub uvms_dds_smoke_sub uvms_dds_qos_dump)
uvms_set_warnings(uvms_dds_system_test)
uvms_discover_tests(uvms_dds_system_test PROPERTIES TIMEOUT 30 LABELS "system;dds")
