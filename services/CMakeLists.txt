# DDS services. common/ is the adapter library they all link (uvms::dds); each service
# executable (plant, reference, disturbance, mpc, fuzzy, supervisor) gets its own folder.
add_subdirectory(common)
