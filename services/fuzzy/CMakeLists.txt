# uvms-fuzzy: the compensator (estimator + fuzzy) -> Compensation.
add_executable(uvms-fuzzy main.cpp fuzzy_service.cpp)
target_link_libraries(uvms-fuzzy PRIVATE uvms::svc_kit uvms::rmpf spdlog::spdlog)
uvms_set_warnings(uvms-fuzzy)
