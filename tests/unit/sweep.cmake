# archsim run --plot/--csv, archsim sweep and archsim phase on cheap scenes (issue 3).
if(TARGET archsim)
  add_test(NAME test_sweep COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/test_sweep.sh $<TARGET_FILE:archsim>)
  set_tests_properties(test_sweep PROPERTIES LABELS unit TIMEOUT 300
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
# archsim run --from and archsim chain: continuation, lineage, the stored steps (issue 10).
if(TARGET archsim)
  add_test(NAME test_chain COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/test_chain.sh $<TARGET_FILE:archsim>)
  set_tests_properties(test_chain PROPERTIES LABELS unit TIMEOUT 300
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
# archsim cusp: up and down paths per M, the second pass, the tables and picture (issue 10).
if(TARGET archsim)
  add_test(NAME test_cusp_cli COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/test_cusp.sh $<TARGET_FILE:archsim>)
  set_tests_properties(test_cusp_cli PROPERTIES LABELS unit TIMEOUT 300
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
