# uvms_disturbance_check: the one check of a DisturbanceRequest, shared by the injector and
# uvmsctl inject. uvms-disturbance: the disturbance injector (scenario schedule + runtime
# requests, DisturbanceList of what is active).
add_library(uvms_disturbance_check request_check.cpp)
add_library(uvms::disturbance_check ALIAS uvms_disturbance_check)
target_include_directories(uvms_disturbance_check PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uvms_disturbance_check PUBLIC uvms::sim uvms::idl)
uvms_set_warnings(uvms_disturbance_check)

add_executable(uvms-disturbance main.cpp disturbance_service.cpp)
target_link_libraries(uvms-disturbance PRIVATE uvms::service_kit uvms::disturbance_check
                      spdlog::spdlog)
uvms_set_warnings(uvms-disturbance)
