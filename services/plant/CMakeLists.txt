# uvms-plant: the true plant participant. plant_step: its pure step function (the input
# guard and fail-safe hold law of safety.cpp included; unit-tested without DDS).
add_library(uvms_plant_step safety.cpp plant_step.cpp)
add_library(uvms::plant_step ALIAS uvms_plant_step)
target_include_directories(uvms_plant_step PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uvms_plant_step PUBLIC uvms::plant uvms::sim uvms::conversions)
uvms_set_warnings(uvms_plant_step)

add_executable(uvms-plant main.cpp plant_service.cpp)
target_link_libraries(uvms-plant PRIVATE uvms::plant_step uvms::runtime uvms::conversions spdlog::spdlog)
uvms_set_warnings(uvms-plant)
