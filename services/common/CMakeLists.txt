# uvms::shm: which /dev/shm files live processes use (plain POSIX; the launcher links it
# without DDS).
add_library(uvms_shm STATIC shm/src/in_use.cpp)
add_library(uvms::shm ALIAS uvms_shm)
target_include_directories(uvms_shm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/shm/include)
uvms_set_warnings(uvms_shm)

# uvms::dds: the adapter every DDS service builds on (participant, typed endpoints,
# listener inboxes, lifecycle, IDL <-> Eigen conversions). No control law in here.
add_library(uvms_dds
  src/participant.cpp
  src/lifecycle.cpp
  src/realtime.cpp
  src/conversions.cpp
  src/security.cpp
  src/fastdds_security_fixes.cpp
  src/run_end.cpp
  src/participant_slot.cpp
  src/vehicle_host.cpp)
add_library(uvms::dds ALIAS uvms_dds)
target_include_directories(uvms_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(uvms_dds
  PUBLIC uvms::idl uvms::rmpf nlohmann_json::nlohmann_json spdlog::spdlog
  PRIVATE CLI11::CLI11 uvms::shm ${CMAKE_DL_LIBS})
# Every executable that links uvms::dds exports the three Fast DDS functions that
# fastdds_security_fixes.cpp defines, so the library's own calls bind to them.
foreach(_sym
    _ZN8eprosima8fastrtps4rtps8security15SecurityManager23match_builtin_endpointsERKNS1_20ParticipantProxyDataE
    _ZN8eprosima8fastrtps4rtps8security15SecurityManager36match_builtin_key_exchange_endpointsERKNS1_20ParticipantProxyDataE
    _ZN8eprosima8fastrtps4rtps8security20AESGCMGMAC_Transform18compute_sessionkeyERSt5arrayIhLm32EEbRKS5_S8_ji)
  target_link_options(uvms_dds INTERFACE "LINKER:--export-dynamic-symbol=${_sym}")
endforeach()
# Fallback profiles file when neither --qos nor FASTRTPS_DEFAULT_PROFILES_FILE is given.
set(UVMS_QOS_DIR ${PROJECT_SOURCE_DIR}/config/qos CACHE PATH "Directory of the Fast DDS XML profiles")
target_compile_definitions(uvms_dds PRIVATE UVMS_DEFAULT_QOS_FILE="${UVMS_QOS_DIR}/profiles.xml")
uvms_set_warnings(uvms_dds)

# uvms::loop_stats: constant-memory run percentiles for the service loops (header only,
# no DDS).
add_library(uvms_loop_stats INTERFACE)
add_library(uvms::loop_stats ALIAS uvms_loop_stats)
target_include_directories(uvms_loop_stats INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/stats/include)
