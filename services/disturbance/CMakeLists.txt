# uvms-disturbance: the disturbance injector (scenario schedule + runtime requests).
add_executable(uvms-disturbance main.cpp disturbance_service.cpp)
target_link_libraries(uvms-disturbance PRIVATE uvms::service_kit spdlog::spdlog)
uvms_set_warnings(uvms-disturbance)
