add_subdirectory(plant)
add_subdirectory(control)
add_subdirectory(fuzzy)
add_subdirectory(sim)
