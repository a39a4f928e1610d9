# openapi.yaml linted with a real linter (@redocly/cli, pinned in tools/package.json).
# Skipped (not failed) only where npm is absent.
add_test(NAME openapi_lint
         COMMAND ${CMAKE_CURRENT_LIST_DIR}/lint_openapi.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(openapi_lint PROPERTIES LABELS "integration" TIMEOUT 300
                     SKIP_RETURN_CODE 77)
