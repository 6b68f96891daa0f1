# uvms-plant: the true plant participant. Also home of uvms::service_kit, the command line,
# timing, statistics and telemetry shared by uvms-plant, uvms-reference and uvms-disturbance.
add_library(uvms_service_kit kit/kit.cpp)
add_library(uvms::service_kit ALIAS uvms_service_kit)
target_include_directories(uvms_service_kit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/kit)
target_link_libraries(uvms_service_kit
  PUBLIC uvms::dds uvms::sim uvms::loop_stats CLI11::CLI11 nlohmann_json::nlohmann_json
  PRIVATE uvms::config uvms::io spdlog::spdlog)
uvms_set_warnings(uvms_service_kit)

# Input guard and fail-safe hold law: pure (Eigen + plant model), unit-tested on its own.
add_library(uvms_plant_safety safety.cpp)
add_library(uvms::plant_safety ALIAS uvms_plant_safety)
target_include_directories(uvms_plant_safety PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uvms_plant_safety PUBLIC uvms::plant uvms::sim)
uvms_set_warnings(uvms_plant_safety)

add_executable(uvms-plant main.cpp plant_service.cpp)
target_link_libraries(uvms-plant PRIVATE uvms::service_kit uvms::plant uvms::plant_safety spdlog::spdlog)
uvms_set_warnings(uvms-plant)
