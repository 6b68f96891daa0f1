# Controller cores: Eigen only (plus the plant model they use as their nominal belief).
set(UVMS_CONTROL_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_library(uvms_mpc src/mpc.cpp)
add_library(uvms::mpc ALIAS uvms_mpc)
target_include_directories(uvms_mpc PUBLIC ${UVMS_CONTROL_INCLUDE})
target_link_libraries(uvms_mpc PUBLIC uvms::plant)
uvms_set_warnings(uvms_mpc)

add_library(uvms_estimator src/estimator.cpp src/estimator_design.cpp)
add_library(uvms::estimator ALIAS uvms_estimator)
target_include_directories(uvms_estimator PUBLIC ${UVMS_CONTROL_INCLUDE})
target_link_libraries(uvms_estimator PUBLIC uvms::plant)
uvms_set_warnings(uvms_estimator)

add_library(uvms_fuzzy src/fuzzy.cpp)
add_library(uvms::fuzzy ALIAS uvms_fuzzy)
target_include_directories(uvms_fuzzy PUBLIC ${UVMS_CONTROL_INCLUDE})
target_link_libraries(uvms_fuzzy PUBLIC uvms::plant)
uvms_set_warnings(uvms_fuzzy)

add_library(uvms_rmpf src/rmpf.cpp)
add_library(uvms::rmpf ALIAS uvms_rmpf)
target_include_directories(uvms_rmpf PUBLIC ${UVMS_CONTROL_INCLUDE})
target_link_libraries(uvms_rmpf PUBLIC uvms::mpc uvms::estimator uvms::fuzzy)
uvms_set_warnings(uvms_rmpf)
