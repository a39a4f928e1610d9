# archsim study accuracy --quick: every rung in the table, errors falling along the Q ladder, the
# rtol rungs within the Q step, a positive order in Q, resumable cache (issue 5).
if(TARGET archsim)
  add_test(NAME test_study COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/test_study.sh $<TARGET_FILE:archsim>)
  set_tests_properties(test_study PROPERTIES LABELS regression TIMEOUT 900
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
