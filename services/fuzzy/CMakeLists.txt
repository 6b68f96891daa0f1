# uvms-fuzzy: the compensator. fuzzy_step: its pure step function (no DDS).
add_library(uvms_fuzzy_step fuzzy_step.cpp)
add_library(uvms::fuzzy_step ALIAS uvms_fuzzy_step)
target_include_directories(uvms_fuzzy_step PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uvms_fuzzy_step PUBLIC uvms::conversions)
uvms_set_warnings(uvms_fuzzy_step)

add_executable(uvms-fuzzy main.cpp fuzzy_service.cpp)
target_link_libraries(uvms-fuzzy PRIVATE uvms::fuzzy_step uvms::runtime uvms::conversions)
uvms_set_warnings(uvms-fuzzy)
