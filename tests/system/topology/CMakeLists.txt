# The compose topology in network namespaces (docs/deploy.md): each participant in its own
# namespace on one bridge, started by docker/entrypoint.sh with the image's UDP-only QoS; a
# short paper scenario in lockstep must equal the in-process run. Needs root and
# `ip netns` (skipped with exit 77 otherwise). Both runs carry the operator's
# uvmsctl inject + status + mode from a seventh namespace. Each uvmsctl call needs seconds
# of discovery (inject about 3 s, status 2.5 s in a CI log), so those runs are paced at real
# time (plant --pace 1) and last 16 s: inject at 8 s, switch at 12 s. Unpaced, 12000 steps
# can take 9 s, and a mode request 2.5 s before the end gets no answer.
find_program(UVMS_BASH bash REQUIRED)
set(_deps uvms-launch uvms-recorder uvms-plant uvms-reference uvms-disturbance uvms-mpc
  uvms-fuzzy uvms-supervisor uvmsctl)
foreach(_t IN LISTS _deps)
  if(NOT TARGET ${_t})
    return()  # a build without the DDS services has no topology to test
  endif()
endforeach()

function(uvms_topology_test name discovery)
  add_test(NAME ${name}
    COMMAND ${UVMS_WITH_DOMAINS} ${UVMS_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/topology_test.sh
      ${PROJECT_SOURCE_DIR} $<TARGET_FILE_DIR:uvms-launch> ${discovery} claimed
      ${CMAKE_CURRENT_BINARY_DIR}/work/${name} ${ARGN})
  # A whole multi-process loop: serialised with the other loops (2 cores).
  set_tests_properties(${name} PROPERTIES LABELS "system;topology;slow" TIMEOUT 240
    SKIP_RETURN_CODE 77 RESOURCE_LOCK uvms_cpu)
endfunction()

# The compose deployment as it starts by default: secured (credentials service, one
# identity per participant). The discovery-server variant runs open: Fast DDS 2.9.1's
# discovery server has no DDS Security (compose needs UVMS_INSECURE=1 for it too).
uvms_topology_test(uvms_topology_multicast_uvmsctl multicast ctl 16)
uvms_topology_test(uvms_topology_discovery_server_uvmsctl server ctl 16)
set_property(TEST uvms_topology_discovery_server_uvmsctl APPEND PROPERTY ENVIRONMENT UVMS_TEST_INSECURE=1)

# Packet loss (issue #6): 5 % and 20 % of every participant's unicast datagrams dropped by
# nftables inside the test's namespaces; lockstep must still equal the in-process run.
# Open, as they were measured: they test the QoS under loss, not security.
uvms_topology_test(uvms_topology_loss5 multicast - 3)
set_property(TEST uvms_topology_loss5 APPEND PROPERTY ENVIRONMENT UVMS_TEST_LOSS=5 UVMS_TEST_INSECURE=1)
uvms_topology_test(uvms_topology_loss20 multicast - 2)
set_property(TEST uvms_topology_loss20 APPEND PROPERTY ENVIRONMENT UVMS_TEST_LOSS=20 UVMS_TEST_INSECURE=1)
# 20 % loss: about 23 ms a step on a quiet machine, several times that on a busy one.
set_tests_properties(uvms_topology_loss5 uvms_topology_loss20 PROPERTIES TIMEOUT 480)
# The lockstep streams are TRANSIENT_LOCAL: with loss a writer's SEDP can match a reader
# only after sample 0 was written, and VOLATILE would never deliver it (docs/qos.md).
# The same in real time (1 kHz): stable (finite, bounded, completed) at 0, 5 and 20 % loss;
# tracking RMSE, deadline misses and the plant's hold time are reported (docs/reliability.md).
foreach(_loss 0 5 20)
  uvms_topology_test(uvms_topology_realtime_loss${_loss} multicast - 3)
  set_property(TEST uvms_topology_realtime_loss${_loss} APPEND PROPERTY ENVIRONMENT
    UVMS_TEST_LOSS=${_loss} UVMS_TEST_CLOCK=realtime UVMS_TEST_INSECURE=1)
endforeach()
# The secured compose deployment in real time (1 kHz, no loss): the same stability checks
# as the open uvms_topology_realtime_loss0; how it compares is a benchmark (docs/security.md).
uvms_topology_test(uvms_topology_realtime_secured multicast - 3)
set_property(TEST uvms_topology_realtime_secured APPEND PROPERTY ENVIRONMENT UVMS_TEST_CLOCK=realtime)
