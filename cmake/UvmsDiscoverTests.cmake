# uvms_discover_tests(TARGET LABELS l1 [l2 ...] [other gtest_discover_tests arguments]):
# gtest_discover_tests with every label applied. CMake 3.25 flattens a list given as
# LABELS inside its PROPERTIES (the second label becomes a property name), so `ctest -LE
# slow` would still run tests labelled "system;slow". The labels are set instead by a
# ctest include file that runs after the discovered tests were added.
include(GoogleTest)
function(uvms_discover_tests target)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "LABELS")
  if(arg_UNPARSED_ARGUMENTS)
    list(GET arg_UNPARSED_ARGUMENTS -1 _last)
    if(_last STREQUAL "PROPERTIES")  # LABELS was its only property
      list(POP_BACK arg_UNPARSED_ARGUMENTS)
    endif()
  endif()
  string(MD5 _id "${target};${arg_UNPARSED_ARGUMENTS}")
  set(_list "uvms_tests_${_id}")
  gtest_discover_tests(${target} TEST_LIST ${_list} ${arg_UNPARSED_ARGUMENTS})
  string(REPLACE "\\;" ";" _labels "${arg_LABELS}")  # PARSE_ARGV keeps a quoted list's ; escaped
  set(_file "${CMAKE_CURRENT_BINARY_DIR}/${target}_${_id}_labels.cmake")
  file(WRITE "${_file}"
       "if(DEFINED ${_list})\n  set_tests_properties(\${${_list}} PROPERTIES LABELS \"${_labels}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${_file}")
endfunction()
