# uvms::svc_kit: the common CLI, start-up, loop statistics and status tracking shared by
# uvms-mpc, uvms-fuzzy, uvms-supervisor and uvmsctl (candidate for services/common).
add_library(uvms_svc_kit kit/src/kit.cpp)
add_library(uvms::svc_kit ALIAS uvms_svc_kit)
target_include_directories(uvms_svc_kit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/kit/include)
target_link_libraries(uvms_svc_kit
  PUBLIC uvms::dds uvms::sim uvms::loop_stats CLI11::CLI11 nlohmann_json::nlohmann_json
  PRIVATE uvms::config uvms::io spdlog::spdlog)
uvms_set_warnings(uvms_svc_kit)

# uvms-mpc: MpcLaw + combine -> ActuatorCommand.
add_executable(uvms-mpc main.cpp mpc_service.cpp)
target_link_libraries(uvms-mpc PRIVATE uvms::svc_kit uvms::rmpf spdlog::spdlog)
uvms_set_warnings(uvms-mpc)
