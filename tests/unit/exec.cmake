# The CLI's process pool (src/exec): sweep and study stop alike on SIGTERM.
if(TARGET archsim)
  add_test(NAME test_exec COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/test_exec.sh $<TARGET_FILE:archsim>)
  set_tests_properties(test_exec PROPERTIES LABELS unit TIMEOUT 300
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
