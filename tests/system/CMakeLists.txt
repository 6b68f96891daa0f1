# System tests: real processes talking over DDS.
add_subdirectory(dds)
add_subdirectory(docker)
add_subdirectory(services_a)  # plant, reference, disturbance smoke tests
add_subdirectory(services_b)  # mpc, fuzzy, supervisor, uvmsctl
add_subdirectory(lockstep)  # distributed lockstep/realtime runs through uvms-launch
add_subdirectory(reliability)  # fail-safe hold, restarts, hostile input
add_subdirectory(perf)  # allocation-free loops, several vehicles in one domain (domains 140-169)
add_subdirectory(topology)  # compose topology in network namespaces, root only (domains 80-99)
add_subdirectory(security)  # DDS Security: credentials, secured run, intruders, capture
add_subdirectory(interop)  # Cyclone DDS C reader against the Fast DDS services (domains 70-79)
add_subdirectory(operator)  # uvmsctl inject/clear/list/topics/echo/record (domains 60-69)
