# uvms-reference: publishes the scenario's desired trajectory ahead of the plant.
add_executable(uvms-reference main.cpp reference_service.cpp)
target_link_libraries(uvms-reference PRIVATE uvms::service_kit spdlog::spdlog)
uvms_set_warnings(uvms-reference)
