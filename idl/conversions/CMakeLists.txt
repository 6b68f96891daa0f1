# uvms::conversions: where the IDL types meet the control cores, and nowhere else: IDL <->
# Eigen conversions, the control meaning of a SupervisorStatus, the rule set of each type
# the control services read, and their scenario file. The only target that links both
# uvms::idl and the cores; the runtime and the cores link neither the other.
add_library(uvms_conversions src/conversions.cpp src/status.cpp src/rules.cpp src/scenario.cpp)
add_library(uvms::conversions ALIAS uvms_conversions)
target_include_directories(uvms_conversions PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(uvms_conversions PUBLIC uvms::idl uvms::rmpf uvms::sim uvms::runtime PRIVATE uvms::config)
uvms_set_warnings(uvms_conversions)
