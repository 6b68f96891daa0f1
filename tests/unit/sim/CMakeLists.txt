add_executable(uvms_test_sim
  reference_test.cpp
  mode_schedule_test.cpp
  disturbance_test.cpp
  metrics_test.cpp
  config_test.cpp
  io_test.cpp)
target_link_libraries(uvms_test_sim PRIVATE uvms::sim uvms::config uvms::io
  nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(uvms_test_sim PRIVATE UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
uvms_set_warnings(uvms_test_sim)
uvms_discover_tests(uvms_test_sim LABELS "unit;sim")
