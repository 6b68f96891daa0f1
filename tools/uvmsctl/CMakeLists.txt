# uvmsctl: one source file per subcommand or family (disturbance_commands.cpp: inject, clear,
# list; monitor_commands.cpp: topics, echo, record; sample_json.cpp: every type as JSON).
add_executable(uvmsctl main.cpp mode_command.cpp status_command.cpp disturbance_commands.cpp
                       monitor_commands.cpp plot_command.cpp help_command.cpp sample_json.cpp)
target_link_libraries(uvmsctl PRIVATE uvms::runtime uvms::conversions uvms::disturbance_check
                                      uvms::recording uvms::io uvms::config
                                      spdlog::spdlog CLI11::CLI11 nlohmann_json::nlohmann_json)
# `uvmsctl plot` runs the repository's plotter unless $UVMS_PLOT names another.
target_compile_definitions(uvmsctl PRIVATE UVMS_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/plot")
uvms_set_warnings(uvmsctl)

# Bash completion, next to the executables in the build tree (source it, or install it).
configure_file(uvmsctl.bash ${CMAKE_BINARY_DIR}/share/bash-completion/completions/uvmsctl COPYONLY)
install(TARGETS uvmsctl RUNTIME DESTINATION bin)
install(FILES uvmsctl.bash DESTINATION share/bash-completion/completions RENAME uvmsctl)
