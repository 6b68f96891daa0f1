# Transport floor: two-process Fast DDS ping-pong (a bench command, not Google Benchmark).
add_executable(uvms_bench_transport transport_bench.cpp)
target_link_libraries(uvms_bench_transport PRIVATE uvms::runtime CLI11::CLI11)
target_compile_definitions(uvms_bench_transport PRIVATE UVMS_QOS_DIR="${UVMS_QOS_DIR}")
uvms_set_warnings(uvms_bench_transport)
