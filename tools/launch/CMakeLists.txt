# uvms-launch: process launcher of the distributed run and the distributed paper comparison.
add_executable(uvms-launch main.cpp process.cpp run.cpp paper.cpp compare.cpp compare_command.cpp
  progress.cpp)
target_link_libraries(uvms-launch PRIVATE uvms::sim uvms::config uvms::io uvms::shm uvms::parse CLI11::CLI11
  spdlog::spdlog nlohmann_json::nlohmann_json)
target_sources(uvms-launch PRIVATE vehicles.cpp)  # run --vehicles N
uvms_set_warnings(uvms-launch)
