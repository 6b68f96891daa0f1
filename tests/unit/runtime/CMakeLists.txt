# The runtime's rules without DDS: declared inputs (windows, rule sets, refusals by reason),
# the join of lockstep and real time (waiting, staleness, superseded triggers), strict
# options, the end of a run whose plant left, the /dev/shm clean-up, and refusals per writer
# (monotone steps, the rate-limited burst log), the plant progress stream's cadence, the
# thread-id cache Fast DDS's debug checks call, and the bound on a hanging teardown.
add_executable(uvms_test_runtime inputs_test.cpp join_test.cpp options_test.cpp shm_test.cpp refusals_test.cpp
  progress_test.cpp thread_id_cache_test.cpp teardown_watchdog_test.cpp)
target_link_libraries(uvms_test_runtime PRIVATE uvms::runtime uvms::shm GTest::gtest_main)
uvms_set_warnings(uvms_test_runtime)
uvms_discover_tests(uvms_test_runtime PROPERTIES LABELS "unit;runtime")
