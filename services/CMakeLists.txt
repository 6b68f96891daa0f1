# DDS services. common/ is the adapter library they all link (uvms::dds); each service
# executable (plant, reference, disturbance, mpc, fuzzy, supervisor) gets its own folder.
add_subdirectory(common)
add_subdirectory(plant)  # also uvms::service_kit, used by reference and disturbance
add_subdirectory(reference)
add_subdirectory(disturbance)
add_subdirectory(mpc)  # also uvms::svc_kit, used by fuzzy, supervisor and tools/uvmsctl
add_subdirectory(fuzzy)
add_subdirectory(supervisor)
