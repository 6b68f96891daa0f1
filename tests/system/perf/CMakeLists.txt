# Performance properties that are pass/fail (speed itself is for tools/bench): the service
# loops allocate no heap memory once running, and N vehicles share one domain with each
# vehicle's result equal to its in-process run.
add_library(uvms_alloc_counter MODULE alloc_counter.cpp)
target_link_libraries(uvms_alloc_counter PRIVATE ${CMAKE_DL_LIBS})
uvms_set_warnings(uvms_alloc_counter)

add_executable(uvms_perf_system_test perf_system_test.cpp)
target_link_libraries(uvms_perf_system_test PRIVATE uvms::test_support uvms::sim uvms::config uvms::io
  nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(uvms_perf_system_test PRIVATE
  UVMS_LAUNCH="$<TARGET_FILE:uvms-launch>"
  UVMS_ALLOC_COUNTER="$<TARGET_FILE:uvms_alloc_counter>"
  UVMS_PAPER_JSON="${PROJECT_SOURCE_DIR}/config/paper.json"
  UVMS_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work")
add_dependencies(uvms_perf_system_test uvms_alloc_counter uvms-launch uvms-recorder uvms-plant
  uvms-reference uvms-disturbance uvms-mpc uvms-fuzzy uvms-supervisor)
uvms_set_warnings(uvms_perf_system_test)
uvms_discover_tests(uvms_perf_system_test TEST_FILTER "-PerfSystem.SixtyFour*" PROPERTIES
  TIMEOUT 240 RESOURCE_LOCK uvms_cpu LABELS "system;perf")
# 64 vehicles: a minute or more on two cores.
uvms_discover_tests(uvms_perf_system_test TEST_FILTER "PerfSystem.SixtyFour*" PROPERTIES
  TIMEOUT 420 RESOURCE_LOCK uvms_cpu LABELS "system;perf;slow")

# tools/bench_ab.py (the side-by-side comparison docs/performance.md quotes) end to end: one
# pair of the same build (B with one more launcher option, which must reach uvms-launch),
# each run completes and the report has the medians and ratio line.
add_test(NAME PerfSystem.BenchAbComparesTwoSidesRunByRun
  COMMAND ${PROJECT_SOURCE_DIR}/tools/bench_ab.py
          --a ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} --b ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
          --b-args "--stall-timeout 60"
          --pairs 1 --seconds 0.5 --domain 160 --work ${CMAKE_CURRENT_BINARY_DIR}/bench_ab)
set_tests_properties(PerfSystem.BenchAbComparesTwoSidesRunByRun PROPERTIES TIMEOUT 120
  RESOURCE_LOCK uvms_cpu LABELS "system;perf"
  PASS_REGULAR_EXPRESSION "step_p50_us +[0-9.]+ +[0-9.]+ +[0-9.]+"
  FAIL_REGULAR_EXPRESSION "run failed")
# A side's options that do not parse are a usage error before anything runs.
add_test(NAME PerfSystem.BenchAbRefusesUnparsableSideArgs
  COMMAND ${PROJECT_SOURCE_DIR}/tools/bench_ab.py
          --a ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} --b ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
          --b-args "--rt-priority 'unclosed" --pairs 1 --seconds 0.5 --domain 160
          --work ${CMAKE_CURRENT_BINARY_DIR}/bench_ab_bad)
set_tests_properties(PerfSystem.BenchAbRefusesUnparsableSideArgs PROPERTIES TIMEOUT 30
  LABELS "system;perf" PASS_REGULAR_EXPRESSION "bench_ab: --b-args: .*allowed"
  FAIL_REGULAR_EXPRESSION "b 0:|run failed")

# The bench's own probes (tools/bench runs them): the wake-up floor counts every tick it
# was asked for, refuses a rate out of range before it starts; the transport ping-pong
# with the ping written from a loaned sample completes every round trip.
if(UVMS_BUILD_BENCH)
  find_program(UVMS_BASH bash REQUIRED)
  add_test(NAME PerfSystem.WakeupProbeCountsEveryTick
    COMMAND $<TARGET_FILE:uvms_bench_wakeup> --rate-hz 200 --seconds 0.5 --json-only)
  set_tests_properties(PerfSystem.WakeupProbeCountsEveryTick PROPERTIES TIMEOUT 30
    LABELS "system;perf" PASS_REGULAR_EXPRESSION "\"ticks\":100,\"whole_period_late\":[0-9]+")
  add_test(NAME PerfSystem.WakeupProbeRefusesARateOutOfRange
    COMMAND $<TARGET_FILE:uvms_bench_wakeup> --rate-hz 0 --seconds 1)
  set_tests_properties(PerfSystem.WakeupProbeRefusesARateOutOfRange PROPERTIES TIMEOUT 30
    LABELS "system;perf" PASS_REGULAR_EXPRESSION "--rate-hz: .*range" FAIL_REGULAR_EXPRESSION "\"bench\"")
  add_test(NAME PerfSystem.TransportPingPongWithLoanedPingCompletes
    COMMAND ${UVMS_WITH_DOMAINS} ${UVMS_BASH} -c
            "exec \"$0\" --transport shm --samples 50 --warmup 10 --loan --json-only --domain \"$UVMS_TEST_DOMAIN\""
            $<TARGET_FILE:uvms_bench_transport>)
  set_tests_properties(PerfSystem.TransportPingPongWithLoanedPingCompletes PROPERTIES TIMEOUT 60
    LABELS "system;perf" PASS_REGULAR_EXPRESSION "\"ping_loaned\":true.*\"timeouts\":0,")
endif()
