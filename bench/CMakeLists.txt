find_package(benchmark REQUIRED)
# One benchmark executable per area; tools/bench runs them all.
function(uvms_add_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE benchmark::benchmark)
  uvms_set_warnings(${name})
endfunction()

uvms_add_bench(uvms_bench_plant plant_bench.cpp)
target_link_libraries(uvms_bench_plant PRIVATE benchmark::benchmark_main uvms::plant)

include(UvmsFuzzylite)
uvms_add_bench(uvms_bench_fuzzy fuzzy_bench.cpp)
target_link_libraries(uvms_bench_fuzzy PRIVATE benchmark::benchmark_main uvms::fuzzy PkgConfig::fuzzylite)
# The fuzzylite oracle engine is shared with the fuzzy tests.
target_include_directories(uvms_bench_fuzzy PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/fuzzy)

uvms_add_bench(uvms_bench_control control_bench.cpp)
target_link_libraries(uvms_bench_control PRIVATE benchmark::benchmark_main uvms::rmpf)

# The scenario bench links the sim library once it exists (owner adds it).
uvms_add_bench(uvms_bench_scenario scenario_bench.cpp)
target_link_libraries(uvms_bench_scenario PRIVATE benchmark::benchmark_main uvms::sim uvms::config)
target_compile_definitions(uvms_bench_scenario PRIVATE UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(UVMS_BUILD_DDS)
  add_subdirectory(transport)
  add_subdirectory(wakeup)
endif()
