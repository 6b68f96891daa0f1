# The DDS services. runtime/ is the one runtime they all build on (uvms::runtime, also used
# by the recorder and uvmsctl); each service (plant, reference, disturbance, mpc, fuzzy,
# supervisor) has its own folder: main.cpp, a pure step function and the service's vehicle.
add_subdirectory(runtime)
add_subdirectory(plant)
add_subdirectory(reference)
add_subdirectory(disturbance)
add_subdirectory(mpc)
add_subdirectory(fuzzy)
add_subdirectory(supervisor)
