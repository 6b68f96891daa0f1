# System tests: real processes talking over DDS.
add_subdirectory(dds)
add_subdirectory(docker)
add_subdirectory(services_b)  # mpc, fuzzy, supervisor, uvmsctl
