# uvms-mpc: the MPC core. mpc_step: its pure step function (no DDS).
add_library(uvms_mpc_step mpc_step.cpp)
add_library(uvms::mpc_step ALIAS uvms_mpc_step)
target_include_directories(uvms_mpc_step PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uvms_mpc_step PUBLIC uvms::conversions)
uvms_set_warnings(uvms_mpc_step)

add_executable(uvms-mpc main.cpp mpc_service.cpp)
target_link_libraries(uvms-mpc PRIVATE uvms::mpc_step uvms::runtime uvms::conversions spdlog::spdlog)
uvms_set_warnings(uvms-mpc)
