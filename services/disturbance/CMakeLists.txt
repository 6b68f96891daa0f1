# uvms_disturbance_check: the one check of a DisturbanceRequest, shared by the injector and
# uvmsctl inject. disturbance_step: the injector's pure step. uvms-disturbance: the service.
add_library(uvms_disturbance_check request_check.cpp)
add_library(uvms::disturbance_check ALIAS uvms_disturbance_check)
target_include_directories(uvms_disturbance_check PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uvms_disturbance_check PUBLIC uvms::sim uvms::idl)
uvms_set_warnings(uvms_disturbance_check)

add_library(uvms_disturbance_step disturbance_step.cpp)
add_library(uvms::disturbance_step ALIAS uvms_disturbance_step)
target_link_libraries(uvms_disturbance_step PUBLIC uvms::disturbance_check uvms::conversions)
uvms_set_warnings(uvms_disturbance_step)

add_executable(uvms-disturbance main.cpp disturbance_service.cpp)
target_link_libraries(uvms-disturbance PRIVATE uvms::disturbance_step uvms::runtime uvms::conversions spdlog::spdlog)
uvms_set_warnings(uvms-disturbance)
