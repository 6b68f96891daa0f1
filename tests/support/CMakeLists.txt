# What tests share: the DDS domain allocator (header for C++ tests, with_domains for shell
# tests); the C++ one also clears its domains' SHM leftovers, hence uvms::shm.
add_library(uvms_test_support INTERFACE)
add_library(uvms::test_support ALIAS uvms_test_support)
target_include_directories(uvms_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
if(UVMS_BUILD_DDS)  # the DDS tests are its only users
  target_link_libraries(uvms_test_support INTERFACE uvms::shm)
endif()
set(UVMS_WITH_DOMAINS ${CMAKE_CURRENT_SOURCE_DIR}/with_domains CACHE INTERNAL "Shell-test domain claim")
