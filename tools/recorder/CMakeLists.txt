# uvms_recording: joins the per-step DDS streams into sim::Sample rows, decides when a
# recording ends, and records one vehicle from queue-mode readers (uvmsctl record).
# uvms-recorder: the recording service the launcher starts (runtime vehicles).
add_library(uvms_recording src/joiner.cpp src/recorder.cpp)
add_library(uvms::recording ALIAS uvms_recording)
target_include_directories(uvms_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(uvms_recording PUBLIC uvms::runtime uvms::sim PRIVATE uvms::conversions spdlog::spdlog)
uvms_set_warnings(uvms_recording)

add_executable(uvms-recorder main.cpp)
target_link_libraries(uvms-recorder PRIVATE uvms::recording uvms::runtime uvms::conversions uvms::io spdlog::spdlog)
uvms_set_warnings(uvms-recorder)
