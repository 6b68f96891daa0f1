# uvmsctl: one source file per subcommand or family (disturbance_commands.cpp: inject, clear,
# list; monitor_commands.cpp: topics, echo, record; sample_json.cpp: every type as JSON).
add_executable(uvmsctl main.cpp mode_command.cpp status_command.cpp disturbance_commands.cpp
                       monitor_commands.cpp sample_json.cpp)
target_link_libraries(uvmsctl PRIVATE uvms::runtime uvms::conversions uvms::disturbance_check
                                      uvms::recording uvms::io uvms::config
                                      spdlog::spdlog CLI11::CLI11 nlohmann_json::nlohmann_json)
uvms_set_warnings(uvmsctl)
