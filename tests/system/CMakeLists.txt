# System tests: real processes talking over DDS.
add_subdirectory(dds)
add_subdirectory(docker)
add_subdirectory(services)  # single services as processes: plant, reference, disturbance, supervisor + uvmsctl
add_subdirectory(lockstep)  # distributed lockstep/realtime runs through uvms-launch
add_subdirectory(reliability)  # fail-safe hold, restarts, hostile input
add_subdirectory(perf)  # allocation-free loops, several vehicles in one domain
add_subdirectory(topology)  # compose topology in network namespaces, root only
add_subdirectory(security)  # DDS Security: credentials, secured run, intruders, capture
add_subdirectory(interop)  # Cyclone DDS C reader against the Fast DDS services
add_subdirectory(operator)  # uvmsctl inject/clear/list/topics/echo/record
