# The engine is a pure library: its archive must not call I/O, environment or process-exit
# functions (style.md rule 1). nm lists the undefined symbols of every object.
add_test(NAME engine_purity
         COMMAND ${CMAKE_COMMAND} -DLIB=$<TARGET_FILE:archsim_engine> -P ${CMAKE_CURRENT_LIST_DIR}/scripts/engine_purity_check.cmake)
set_tests_properties(engine_purity PROPERTIES LABELS unit)
