# DDS Security (docs/security.md): credentials script, every pair of a simultaneous start
# authenticated, a secured lockstep run equal to the open one, intruders without
# credentials / without permission / with forged permissions refused, and no plaintext
# payload on the wire. Domains 100-119. Shell-level test driven by
# ctest; the intruder is a test-only participant, not part of the product.
add_executable(uvms_security_intruder intruder.cpp)
target_link_libraries(uvms_security_intruder PRIVATE uvms::runtime CLI11::CLI11)
uvms_set_warnings(uvms_security_intruder)

# The Fast DDS 2.9.1 workarounds in uvms::runtime: bound in an executable, and the session-key
# cache equal to the library's derivation and to HMAC-SHA256 by OpenSSL (libssl-dev comes
# with libfastrtps-dev).
find_package(OpenSSL REQUIRED)
add_executable(uvms_security_fixes_test security_fixes_test.cpp)
target_link_libraries(uvms_security_fixes_test PRIVATE uvms::runtime OpenSSL::Crypto GTest::gtest_main
  ${CMAKE_DL_LIBS})
uvms_set_warnings(uvms_security_fixes_test)
uvms_discover_tests(uvms_security_fixes_test PROPERTIES LABELS "security")

set(_uvms_security_env
  "UVMS_ROOT=${PROJECT_SOURCE_DIR}"
  "UVMS_BIN_DIR=$<TARGET_FILE_DIR:uvms-launch>"
  "UVMS_INTRUDER=$<TARGET_FILE:uvms_security_intruder>"
  "UVMS_CTL=$<TARGET_FILE:uvmsctl>"
  "UVMS_SECURITY_WORK=${CMAKE_CURRENT_BINARY_DIR}/work")
set(_uvms_security_test ${UVMS_WITH_DOMAINS} ${CMAKE_CURRENT_SOURCE_DIR}/security_test.sh)

add_test(NAME security.credentials COMMAND ${_uvms_security_test} credentials)
set_tests_properties(security.credentials PROPERTIES ENVIRONMENT "${_uvms_security_env}"
  FIXTURES_SETUP uvms_security_creds TIMEOUT 180 LABELS "system;security")

add_test(NAME security.fail_closed COMMAND ${_uvms_security_test} fail_closed)
set_tests_properties(security.fail_closed PROPERTIES ENVIRONMENT "${_uvms_security_env}"
  FIXTURES_REQUIRED uvms_security_creds TIMEOUT 60 LABELS "system;security")

add_test(NAME security.all_pairs COMMAND ${_uvms_security_test} all_pairs)
set_tests_properties(security.all_pairs PROPERTIES ENVIRONMENT "${_uvms_security_env}"
  FIXTURES_REQUIRED uvms_security_creds TIMEOUT 180 LABELS "system;security;slow")

# Two whole loops (open and secured) with captures and intruders: serialised on the cores.
add_test(NAME security.secured_run COMMAND ${_uvms_security_test} secured_run)
set_tests_properties(security.secured_run PROPERTIES ENVIRONMENT "${_uvms_security_env}"
  FIXTURES_REQUIRED uvms_security_creds RESOURCE_LOCK uvms_cpu TIMEOUT 400
  SKIP_RETURN_CODE 77 LABELS "system;security;slow")
add_dependencies(uvms_security_intruder uvms-launch uvms-recorder uvms-plant uvms-reference
  uvms-disturbance uvms-mpc uvms-fuzzy uvms-supervisor uvmsctl)
