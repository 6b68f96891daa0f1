add_subdirectory(plant)
add_subdirectory(control)
add_subdirectory(fuzzy)
add_subdirectory(sim)
if(UVMS_BUILD_DDS)  # the loop statistics and the recorder live with the services
  add_subdirectory(stats)
  add_subdirectory(recording)
endif()
