# uvms_recording: joins the per-step DDS streams into sim::Sample rows (shared with
# uvmsctl record); uvms-recorder: the recording process the launcher starts.
add_library(uvms_recording src/joiner.cpp src/recorder.cpp)
add_library(uvms::recording ALIAS uvms_recording)
target_include_directories(uvms_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(uvms_recording PUBLIC uvms::dds uvms::sim PRIVATE spdlog::spdlog)
uvms_set_warnings(uvms_recording)

add_executable(uvms-recorder main.cpp)
target_link_libraries(uvms-recorder PRIVATE uvms::recording uvms::config uvms::io uvms::dds
  CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)
uvms_set_warnings(uvms-recorder)
