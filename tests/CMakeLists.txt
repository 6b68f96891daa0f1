find_package(GTest REQUIRED)
include(GoogleTest)
include(UvmsDiscoverTests)
add_subdirectory(support)
add_subdirectory(unit)
add_subdirectory(integration)
if(UVMS_BUILD_DDS)
  add_subdirectory(system)
endif()

# The tracked text stays a reference (tools/check_docs.py): no line narrates who did what
# when, docs/ fits 80 KiB with a purpose under every title, and every relative link resolves.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
foreach(_check narration docs links)
  add_test(NAME docs.${_check}
           COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/tools/check_docs.py
                   --root ${PROJECT_SOURCE_DIR} ${_check})
  set_tests_properties(docs.${_check} PROPERTIES LABELS lint TIMEOUT 60)
endforeach()

# Labels of discovered tests arrive whole (a plain "a;b" list in gtest_discover_tests'
# PROPERTIES is flattened into property names): `ctest -LE slow` must leave out the long
# real-time fault tests.
if(UVMS_BUILD_DDS)
  add_test(NAME ctest.labels
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/support/check_labels.py ${PROJECT_BINARY_DIR}
                   HostileRealtime.TenThousandBadSamplesOfEveryKindOnEveryTopicChangeNothingLasting slow)
  set_tests_properties(ctest.labels PROPERTIES LABELS lint TIMEOUT 60)
endif()
