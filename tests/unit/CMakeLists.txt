add_subdirectory(plant)
add_subdirectory(control)
add_subdirectory(fuzzy)
add_subdirectory(sim)
if(UVMS_BUILD_DDS)  # the loop statistics, the recorder and the runtime live with the services
  add_subdirectory(stats)
  add_subdirectory(recording)
  add_subdirectory(runtime)
endif()
