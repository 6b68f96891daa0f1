# The machine's wake-up floor beside a real-time run (tools/bench): no DDS, only the
# runtime's scheduling code, so it wakes as the service loop does.
add_executable(uvms_bench_wakeup wakeup_bench.cpp)
target_link_libraries(uvms_bench_wakeup PRIVATE uvms::runtime CLI11::CLI11 nlohmann_json::nlohmann_json)
uvms_set_warnings(uvms_bench_wakeup)
