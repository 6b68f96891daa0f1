# Interoperability with another DDS vendor: a Cyclone DDS C reader (types generated here,
# at build time, by Cyclone's idlc from the same idl/uvms.idl) against the real Fast DDS
# services. cyclonedds-dev and cyclonedds-tools are in UVMS_APT_PACKAGES, so CI runs it.
find_package(CycloneDDS QUIET)
if(NOT CycloneDDS_FOUND)
  message(WARNING "CycloneDDS not found: the interop test is not built "
                  "(install cyclonedds-dev cyclonedds-tools)")
  return()
endif()
enable_language(C)
# The IDL has fields that differ from their type's name only in case (Mode mode):
# legal for fastddsgen, needs case-sensitive mode in idlc.
idlc_generate(TARGET uvms_cyclone_types FILES ${PROJECT_SOURCE_DIR}/idl/uvms.idl
              FEATURES case-sensitive)
add_executable(uvms_cyclone_reader cyclone_reader.c)
target_link_libraries(uvms_cyclone_reader PRIVATE uvms_cyclone_types CycloneDDS::ddsc m)

add_executable(uvms_interop_test interop_test.cpp)
target_include_directories(uvms_interop_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../operator)
target_link_libraries(uvms_interop_test PRIVATE uvms::test_support uvms::io uvms::sim nlohmann_json::nlohmann_json
                      GTest::gtest_main)
target_compile_definitions(uvms_interop_test PRIVATE
  UVMS_CYCLONE_READER="$<TARGET_FILE:uvms_cyclone_reader>"
  UVMS_LAUNCH="$<TARGET_FILE:uvms-launch>"
  UVMS_PAPER_JSON="${PROJECT_SOURCE_DIR}/config/paper.json"
  UVMS_INTEROP_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work")
add_dependencies(uvms_interop_test uvms_cyclone_reader uvms-launch uvms-recorder uvms-plant
  uvms-reference uvms-disturbance uvms-mpc uvms-fuzzy uvms-supervisor)
uvms_set_warnings(uvms_interop_test)
uvms_discover_tests(uvms_interop_test PROPERTIES
  TIMEOUT 200 RESOURCE_LOCK uvms_cpu LABELS "system;interop")
