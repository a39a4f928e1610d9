# Fit unit tests (issue 12 item 3): the input tables, curvature from shapes on analytic curves,
# the score and length search, the refinement plan (tests/unit/test_fit.c).
if(TARGET archsim_fit)
  archsim_add_test(test_fit SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_fit.c
                   LIBS archsim_fit archsim_engine m LABELS unit TIMEOUT 60)
endif()
# archsim fit and archsim db import on cheap scenes (tests/unit/test_fit_cli.sh).
if(TARGET archsim AND TARGET archsim_fit)
  add_test(NAME test_fit_cli COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/test_fit_cli.sh $<TARGET_FILE:archsim>)
  set_tests_properties(test_fit_cli PROPERTIES LABELS unit TIMEOUT 300
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
