# The one service runtime (docs/architecture.md): options and environment, one participant
# per process, signals, lifecycle, declared inputs and their join, the event loop, heartbeats
# and loop statistics, exit codes. Every service, the recorder and uvmsctl build on it. It
# knows the IDL types but no control core (those meet in uvms::conversions).

# uvms::shm: the files a run keeps in /dev/shm, the removal of what dead processes left, the
# participant-id and domain choice (plain POSIX: uvms-launch links it without DDS).
add_library(uvms_shm STATIC src/shm.cpp src/participant_slot.cpp)
add_library(uvms::shm ALIAS uvms_shm)
target_include_directories(uvms_shm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
uvms_set_warnings(uvms_shm)

# uvms::parse: the strict option and environment parsers and the current-run file (no DDS:
# uvms-launch uses them).
add_library(uvms_parse STATIC src/parse.cpp src/current_run.cpp)
add_library(uvms::parse ALIAS uvms_parse)
target_include_directories(uvms_parse PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
uvms_set_warnings(uvms_parse)

# uvms::loop_stats: constant-memory run percentiles (header only, no DDS).
add_library(uvms_loop_stats INTERFACE)
add_library(uvms::loop_stats ALIAS uvms_loop_stats)
target_include_directories(uvms_loop_stats INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_library(uvms_runtime
  src/options.cpp
  src/logging.cpp
  src/signals.cpp
  src/scheduling.cpp
  src/qos.cpp
  src/security.cpp
  src/fastdds_security_fixes.cpp
  src/thread_id_cache.cpp
  src/teardown_watchdog.cpp
  src/participant.cpp
  src/endpoints.cpp
  src/stats.cpp
  src/inputs.cpp
  src/refusal_log.cpp
  src/join.cpp
  src/process.cpp)
add_library(uvms::runtime ALIAS uvms_runtime)
target_include_directories(uvms_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(uvms_runtime
  PUBLIC uvms::idl uvms::loop_stats uvms::parse CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog
  PRIVATE uvms::shm uvms::files ${CMAKE_DL_LIBS})
# Every executable that links uvms::runtime exports the three Fast DDS functions that
# fastdds_security_fixes.cpp defines and the syscall of thread_id_cache.cpp, so the
# library's own calls bind to them.
foreach(_sym
    syscall
    _ZN8eprosima8fastrtps4rtps8security15SecurityManager23match_builtin_endpointsERKNS1_20ParticipantProxyDataE
    _ZN8eprosima8fastrtps4rtps8security15SecurityManager36match_builtin_key_exchange_endpointsERKNS1_20ParticipantProxyDataE
    _ZN8eprosima8fastrtps4rtps8security20AESGCMGMAC_Transform18compute_sessionkeyERSt5arrayIhLm32EEbRKS5_S8_ji)
  target_link_options(uvms_runtime INTERFACE "LINKER:--export-dynamic-symbol=${_sym}")
endforeach()
# The default QoS files when neither --qos nor UVMS_QOS_FILES is given.
set(UVMS_QOS_DIR ${PROJECT_SOURCE_DIR}/config/qos CACHE PATH "Directory of the Fast DDS XML files")
target_compile_definitions(uvms_runtime PRIVATE UVMS_DEFAULT_QOS_DIR="${UVMS_QOS_DIR}")
uvms_set_warnings(uvms_runtime)
