# uvmsctl: one source file per subcommand (mode, status; inject/echo/record to come).
add_executable(uvmsctl main.cpp mode_command.cpp status_command.cpp)
target_link_libraries(uvmsctl PRIVATE uvms::svc_kit uvms::dds spdlog::spdlog CLI11::CLI11
                                      nlohmann_json::nlohmann_json)
uvms_set_warnings(uvmsctl)
