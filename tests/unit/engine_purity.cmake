# The engine is a pure library: its archive must not call I/O, environment, process-exit or
# thread functions (fortified _chk forms included) and must hold no writable data
# (docs/architecture.md, "What each module promises"). nm lists the undefined symbols, objdump
# the sections of the data objects.
add_test(NAME engine_purity
         COMMAND ${CMAKE_COMMAND} -DLIB=$<TARGET_FILE:archsim_engine> -P ${CMAKE_CURRENT_LIST_DIR}/scripts/engine_purity_check.cmake)
set_tests_properties(engine_purity PROPERTIES LABELS unit)
# The check's self-test: an archive that breaks every rule must fail it.
add_library(purity_bad STATIC ${CMAKE_CURRENT_LIST_DIR}/purity_bad.c)
target_compile_options(purity_bad PRIVATE -D_FORTIFY_SOURCE=2 -O1)
add_test(NAME engine_purity_selftest
         COMMAND ${CMAKE_COMMAND} -DLIB=$<TARGET_FILE:purity_bad> -P ${CMAKE_CURRENT_LIST_DIR}/scripts/engine_purity_check.cmake)
set_tests_properties(engine_purity_selftest PROPERTIES LABELS unit WILL_FAIL TRUE)
