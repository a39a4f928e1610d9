# archsim run --plot/--csv, archsim sweep and archsim phase on cheap scenes (issue 3).
if(TARGET archsim)
  add_test(NAME test_sweep COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/test_sweep.sh $<TARGET_FILE:archsim>)
  set_tests_properties(test_sweep PROPERTIES LABELS unit TIMEOUT 300
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
