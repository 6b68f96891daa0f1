# Unit tests of the MPC law, the perturbation estimator and the RMPF combination.
add_executable(uvms_test_control
  mpc_test.cpp
  estimator_test.cpp
  estimator_design_test.cpp
  rmpf_test.cpp
  allocation_test.cpp)
target_link_libraries(uvms_test_control PRIVATE uvms::rmpf GTest::gtest_main)
uvms_set_warnings(uvms_test_control)
uvms_discover_tests(uvms_test_control LABELS "unit;control")
