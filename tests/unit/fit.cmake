# Fit unit tests (issue 12 item 3): the input tables, curvature from shapes on analytic curves,
# the score and length search, the refinement plan (tests/unit/test_fit.c).
if(TARGET archsim_fit)
  archsim_add_test(test_fit SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_fit.c
                   LIBS archsim_fit archsim_engine m LABELS unit TIMEOUT 60)
endif()
