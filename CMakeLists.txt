cmake_minimum_required(VERSION 3.25)
project(uvms_rmpf VERSION 0.1.0 LANGUAGES CXX
  DESCRIPTION "DDS-based robust MPC + fuzzy compensator control service for a 4-DOF UVMS")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(UvmsWarnings)

option(UVMS_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(UVMS_BUILD_DDS "Build the DDS services (needs Fast DDS 2.9 and fastddsgen)" ON)
include(CTest)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)

# Pure science cores: Eigen only.
add_subdirectory(plant)
add_subdirectory(control)
add_subdirectory(sim)
# Adapters: JSON configuration, files, command-line tools.
add_subdirectory(app)
add_subdirectory(tools)
if(UVMS_BUILD_DDS)
  add_subdirectory(idl)
  add_subdirectory(services)
endif()

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(UVMS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
