# uvms-reference: publishes the scenario's desired trajectory ahead of the plant.
add_library(uvms_reference_step reference_step.cpp)
add_library(uvms::reference_step ALIAS uvms_reference_step)
target_include_directories(uvms_reference_step PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uvms_reference_step PUBLIC uvms::conversions)
uvms_set_warnings(uvms_reference_step)

add_executable(uvms-reference main.cpp reference_service.cpp)
target_link_libraries(uvms-reference PRIVATE uvms::reference_step uvms::runtime uvms::conversions)
uvms_set_warnings(uvms-reference)
