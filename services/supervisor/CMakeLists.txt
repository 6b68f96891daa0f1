# The supervisor's decisions without DDS (unit-tested against the in-process runner).
add_library(uvms_supervisor_core planner.cpp health.cpp)
add_library(uvms::supervisor_core ALIAS uvms_supervisor_core)
target_include_directories(uvms_supervisor_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uvms_supervisor_core PUBLIC uvms::idl uvms::sim PRIVATE uvms::conversions)
uvms_set_warnings(uvms_supervisor_core)

# uvms-supervisor: mode plan + ModeRequests -> SupervisorStatus, RequestAck, HealthStatus.
add_executable(uvms-supervisor main.cpp supervisor_service.cpp)
target_link_libraries(uvms-supervisor PRIVATE uvms::supervisor_core uvms::reference_step uvms::runtime uvms::conversions uvms::files
  spdlog::spdlog)
uvms_set_warnings(uvms-supervisor)
