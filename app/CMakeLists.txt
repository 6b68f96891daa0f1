# Adapters around the pure sim library: JSON configuration and file outputs.
add_library(uvms_config src/config.cpp)
add_library(uvms::config ALIAS uvms_config)
target_include_directories(uvms_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(uvms_config PUBLIC uvms::sim PRIVATE nlohmann_json::nlohmann_json)
uvms_set_warnings(uvms_config)

add_library(uvms_io src/io.cpp)
add_library(uvms::io ALIAS uvms_io)
target_include_directories(uvms_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The summary is returned as nlohmann::json, so the dependency is public.
target_link_libraries(uvms_io PUBLIC uvms::sim nlohmann_json::nlohmann_json)
uvms_set_warnings(uvms_io)
