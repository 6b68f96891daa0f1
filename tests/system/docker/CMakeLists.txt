# Container checks that need neither a Docker engine nor the network: the compose files
# validate, the Dockerfile copies what exists, builds what the project defines and ships
# every library the executables load, the entrypoint validates and passes arguments on.
find_program(UVMS_BASH bash REQUIRED)
set(_repo ${PROJECT_SOURCE_DIR})
set(_here ${CMAKE_CURRENT_SOURCE_DIR})

# The executables docker/Dockerfile builds (ARG UVMS_BINARIES="..."), and which of them
# are targets of this configuration (tests/ is added after every executable's directory).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_repo}/docker/Dockerfile)
file(STRINGS ${_repo}/docker/Dockerfile _arg REGEX "^ARG UVMS_BINARIES=")
string(REGEX REPLACE "^ARG UVMS_BINARIES=\"([^\"]*)\"$" "\\1" _binaries "${_arg}")
separate_arguments(_binaries)
set(_targets)
foreach(_name IN LISTS _binaries)
  if(TARGET ${_name})
    list(APPEND _targets ${_name})
  endif()
endforeach()
list(JOIN _targets " " _targets)

function(uvms_docker_test name)
  add_test(NAME ${name} COMMAND ${UVMS_BASH} ${ARGN})
  # Cheap in CPU but slow to start under load (docker-compose is Python): generous timeout.
  set_tests_properties(${name} PROPERTIES LABELS "docker" TIMEOUT 300)
endfunction()

uvms_docker_test(uvms_docker_compose_config ${_here}/compose_test.sh ${_repo})
set_tests_properties(uvms_docker_compose_config PROPERTIES SKIP_RETURN_CODE 77)
uvms_docker_test(uvms_docker_entrypoint ${_here}/entrypoint_test.sh ${_repo})
# pgrep looks at the whole machine: no other test may run a uvms-disturbance meanwhile.
uvms_docker_test(uvms_docker_entrypoint_health ${_here}/entrypoint_test.sh ${_repo} health)
set_tests_properties(uvms_docker_entrypoint_health PROPERTIES RUN_SERIAL TRUE)

set(_lint ${_here}/docker_lint.sh)
uvms_docker_test(uvms_docker_lint_copy_sources ${_lint} copy-sources ${_repo})
uvms_docker_test(uvms_docker_lint_targets ${_lint} targets ${_repo} "${_targets}")
uvms_docker_test(uvms_docker_lint_entrypoint ${_lint} entrypoint ${_repo})
uvms_docker_test(uvms_docker_lint_packages ${_lint} packages ${_repo})
uvms_docker_test(uvms_docker_lint_runtime_libs ${_lint} runtime-libs ${_repo}
  ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} "${_targets}")
if(TARGET uvms_dds_qos_dump)
  uvms_docker_test(uvms_docker_lint_discovery_qos ${_lint} discovery-qos ${_repo}
    $<TARGET_FILE:uvms_dds_qos_dump>)
else()
  uvms_docker_test(uvms_docker_lint_discovery_qos ${_lint} discovery-qos ${_repo})
endif()
