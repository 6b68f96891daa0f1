# DDS data model: uvms.idl -> C++ at build time with fastddsgen (never committed).
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(UVMS_FASTDDSGEN fastddsgen)
if(NOT UVMS_FASTDDSGEN)
  message(FATAL_ERROR "fastddsgen not found: install the Debian package 'fastddsgen' "
                      "or configure with -DUVMS_BUILD_DDS=OFF")
endif()

set(UVMS_IDL_FILE ${CMAKE_CURRENT_SOURCE_DIR}/uvms.idl)
set(UVMS_IDL_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
# fastddsgen 2.3 with -typeobject writes exactly these six files.
set(UVMS_IDL_GEN_SOURCES
  ${UVMS_IDL_GEN_DIR}/uvms.cxx
  ${UVMS_IDL_GEN_DIR}/uvmsPubSubTypes.cxx
  ${UVMS_IDL_GEN_DIR}/uvmsTypeObject.cxx)
set(UVMS_IDL_GEN_HEADERS
  ${UVMS_IDL_GEN_DIR}/uvms.h
  ${UVMS_IDL_GEN_DIR}/uvmsPubSubTypes.h
  ${UVMS_IDL_GEN_DIR}/uvmsTypeObject.h)

add_custom_command(
  OUTPUT ${UVMS_IDL_GEN_SOURCES} ${UVMS_IDL_GEN_HEADERS}
  # fastddsgen refuses an output directory that does not exist yet.
  COMMAND ${CMAKE_COMMAND} -E make_directory ${UVMS_IDL_GEN_DIR}
  COMMAND ${UVMS_FASTDDSGEN} -typeobject -replace -d ${UVMS_IDL_GEN_DIR} ${UVMS_IDL_FILE}
  # Every struct constructor re-registered every TypeObject: once per process instead.
  COMMAND ${CMAKE_COMMAND} -DFILE=${UVMS_IDL_GEN_DIR}/uvms.cxx
          -P ${PROJECT_SOURCE_DIR}/cmake/UvmsIdlRegisterOnce.cmake
  DEPENDS ${UVMS_IDL_FILE} ${PROJECT_SOURCE_DIR}/cmake/UvmsIdlRegisterOnce.cmake
  COMMENT "fastddsgen: generating C++ for uvms.idl"
  VERBATIM)

add_library(uvms_idl ${UVMS_IDL_GEN_SOURCES} ${UVMS_IDL_GEN_HEADERS})
add_library(uvms::idl ALIAS uvms_idl)
# Consumers include "uvms.h", "uvmsPubSubTypes.h", "uvmsTypeObject.h". SYSTEM so the
# generated headers do not trip the project's warning set in code that includes them.
target_include_directories(uvms_idl SYSTEM PUBLIC $<BUILD_INTERFACE:${UVMS_IDL_GEN_DIR}>)
target_link_libraries(uvms_idl PUBLIC fastrtps fastcdr)
# Generated code: not ours to fix, so no uvms_set_warnings and warnings silenced.
target_compile_options(uvms_idl PRIVATE -w)
set_target_properties(uvms_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_subdirectory(conversions)
