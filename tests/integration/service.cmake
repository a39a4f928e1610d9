# archsimd integration tests (issue 4): the daemon on port 0 against a temporary database,
# driven with libcurl. One ctest per phase (they run in parallel); "contract" runs after all
# of them (fixture) and checks openapi.yaml against what the live daemon answered.
# Labels: integration, and tsan (so `ctest --preset tsan` runs the daemon under TSan).
if(TARGET archsimd)
  pkg_check_modules(CURL REQUIRED IMPORTED_TARGET libcurl)
  add_executable(test_service ${CMAKE_CURRENT_LIST_DIR}/test_service.c)
  target_include_directories(test_service PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_link_libraries(test_service PRIVATE archsim_warnings archsim_store PkgConfig::CURL
                        PkgConfig::JANSSON Threads::Threads)
  set(ARCHSIM_SERVICE_OUT ${CMAKE_BINARY_DIR}/service-contract)
  foreach(phase basic dedupe cancel queue restart kill9 malformed auth methods dbcli lineage study large
                owner attempts edges conns budget chain sweep fit fit_kill9)
    add_test(NAME service_${phase}
             COMMAND test_service ${phase} $<TARGET_FILE:archsimd> ${ARCHSIM_SERVICE_OUT})
    set_tests_properties(service_${phase} PROPERTIES
      LABELS "integration;tsan" TIMEOUT 180 FIXTURES_SETUP service_phases
      ENVIRONMENT "OPENBLAS_NUM_THREADS=1;ARCHSIM_CLI=$<TARGET_FILE:archsim>")
  endforeach()
  # The large phase moves ~30 MB of bodies through the daemon (slow under TSan); the fit phases
  # run 6 to 8 quick simulations each one after another (30 s in release, minutes under TSan).
  set_tests_properties(service_large service_fit service_fit_kill9 PROPERTIES TIMEOUT 600)
  add_test(NAME service_contract
           COMMAND test_service contract $<TARGET_FILE:archsimd> ${ARCHSIM_SERVICE_OUT}
                   ${CMAKE_SOURCE_DIR}/openapi.yaml)
  set_tests_properties(service_contract PROPERTIES
    LABELS "integration;tsan" TIMEOUT 60 FIXTURES_REQUIRED service_phases)
endif()
