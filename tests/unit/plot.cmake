# archsim plot / export (issue 3) on a short real run.
if(TARGET archsim)
  add_test(NAME test_plot COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/test_plot.sh $<TARGET_FILE:archsim>)
  set_tests_properties(test_plot PROPERTIES LABELS unit TIMEOUT 300
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
