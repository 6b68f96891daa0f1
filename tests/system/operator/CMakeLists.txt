# Operator tools against the real executables: uvmsctl inject/clear/list (bad input exit 2
# and nothing changes, service-side rejection, exit 3 without an injector), and one short
# real-time loop where each injected shape is checked in DisturbanceApplied and the plant,
# plus topics/echo/record.
add_executable(uvms_operator_test operator_test.cpp)
target_link_libraries(uvms_operator_test PRIVATE uvms::test_support uvms::runtime uvms::io uvms::sim
                      nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(uvms_operator_test PRIVATE
  UVMSCTL_EXE="$<TARGET_FILE:uvmsctl>"
  UVMS_DISTURBANCE_EXE="$<TARGET_FILE:uvms-disturbance>"
  UVMS_LAUNCH="$<TARGET_FILE:uvms-launch>"
  UVMS_PAPER_JSON="${PROJECT_SOURCE_DIR}/config/paper.json"
  UVMS_OPERATOR_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work")
add_dependencies(uvms_operator_test uvmsctl uvms-launch uvms-recorder uvms-plant uvms-reference
  uvms-disturbance uvms-mpc uvms-fuzzy uvms-supervisor)
uvms_set_warnings(uvms_operator_test)
# One of them runs the six services: RESOURCE_LOCK on all (the others take seconds), since
# discovered tests cannot get properties one by one at configure time.
uvms_discover_tests(uvms_operator_test PROPERTIES TIMEOUT 150 RESOURCE_LOCK uvms_cpu
                     LABELS "system;operator")

# tools/plot compare on real recordings (python3-matplotlib from UVMS_APT_PACKAGES).
add_test(NAME OperatorPlot.CompareFigure
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plot_compare_test.sh $<TARGET_FILE:uvms-sim>
          ${PROJECT_SOURCE_DIR}/tools/plot ${PROJECT_SOURCE_DIR}/config/paper.json
          ${CMAKE_CURRENT_BINARY_DIR}/plot_work)
set_tests_properties(OperatorPlot.CompareFigure PROPERTIES TIMEOUT 120 LABELS "system;operator")

# uvmsctl with nothing running: strict words and numbers (exit 2), the one 5 s timeout and the
# domain/QoS named in every no-answer line (exit 3), help topics, the bash completion.
add_test(NAME OperatorCli.ParsingTimeoutsHelpCompletion
  COMMAND ${UVMS_WITH_DOMAINS} ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:uvmsctl>
          ${CMAKE_BINARY_DIR}/share/bash-completion/completions/uvmsctl ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
set_tests_properties(OperatorCli.ParsingTimeoutsHelpCompletion PROPERTIES TIMEOUT 120 LABELS "system;operator")

# A live run the README's way (uvms-launch without a domain, uvmsctl in "another terminal"):
# status, mode switches, times in the past, echo, a mid-run record, status --watch in a
# 100-column tmux pane, uvmsctl plot --save checked against the run's own rows.
add_test(NAME OperatorLive.ReadmeRun
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/live_run_test.sh $<TARGET_FILE_DIR:uvmsctl> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/live_work)
set_tests_properties(OperatorLive.ReadmeRun PROPERTIES TIMEOUT 300 RESOURCE_LOCK uvms_cpu
                     LABELS "system;operator")
