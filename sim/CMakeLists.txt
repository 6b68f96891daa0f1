# Scenario library: references, disturbances, in-process loop, metrics, claims (Eigen + std).
add_library(uvms_sim
  src/reference.cpp
  src/disturbance.cpp
  src/scenario.cpp
  src/runner.cpp
  src/mode_schedule.cpp
  src/metrics.cpp
  src/paper.cpp
  src/estimator_choice.cpp)
add_library(uvms::sim ALIAS uvms_sim)
target_include_directories(uvms_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(uvms_sim PUBLIC uvms::rmpf uvms::plant)
uvms_set_warnings(uvms_sim)
