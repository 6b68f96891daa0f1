# Command-line tools. uvms-sim: the in-process paper comparison.
add_executable(uvms-sim sim/main.cpp)
target_link_libraries(uvms-sim PRIVATE uvms::sim uvms::config uvms::io spdlog::spdlog CLI11::CLI11)
uvms_set_warnings(uvms-sim)
if(UVMS_BUILD_DDS)
  # Distributed run: the recorder and the process launcher (uvms-launch).
  add_subdirectory(recorder)
  add_subdirectory(launch)
endif()
if(UVMS_BUILD_DDS)
  add_subdirectory(uvmsctl)  # mode, status (one file per subcommand)
endif()
