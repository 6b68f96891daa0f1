# Adapters around the pure sim library: JSON configuration and file outputs.
add_library(uvms_config src/config.cpp)
add_library(uvms::config ALIAS uvms_config)
target_include_directories(uvms_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(uvms_config PUBLIC uvms::sim PRIVATE nlohmann_json::nlohmann_json)
uvms_set_warnings(uvms_config)

# uvms::files: atomic whole-file writes (standard library only; the DDS runtime uses it too).
add_library(uvms_files src/files.cpp)
add_library(uvms::files ALIAS uvms_files)
target_include_directories(uvms_files PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
uvms_set_warnings(uvms_files)

add_library(uvms_io src/io.cpp)
add_library(uvms::io ALIAS uvms_io)
target_include_directories(uvms_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The summary is returned as nlohmann::json, so the dependency is public.
target_link_libraries(uvms_io PUBLIC uvms::sim uvms::files nlohmann_json::nlohmann_json)
uvms_set_warnings(uvms_io)
