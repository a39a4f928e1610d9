# The dashboard in a real headless browser (Debian's Chromium driven by puppeteer-core, pinned in
# tools/package.json): tests/browser/test_dashboard.mjs against a live archsimd. Screenshots go
# to build/<preset>/dashboard-screens. Skipped (exit 77) only where node, Chromium or
# puppeteer-core is absent (scripts/install-deps.sh installs them).
if(TARGET archsimd)
  find_program(ARCHSIM_NODE node)
  if(ARCHSIM_NODE)
    add_test(NAME browser_dashboard
             COMMAND ${ARCHSIM_NODE} ${CMAKE_CURRENT_LIST_DIR}/test_dashboard.mjs
                     $<TARGET_FILE:archsimd> ${CMAKE_SOURCE_DIR}/tools
                     ${CMAKE_BINARY_DIR}/dashboard-screens)
  else()
    add_test(NAME browser_dashboard COMMAND sh -c "echo 'skip: node not found'; exit 77")
  endif()
  set_tests_properties(browser_dashboard PROPERTIES LABELS "browser;integration" TIMEOUT 300
                       SKIP_RETURN_CODE 77 ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
