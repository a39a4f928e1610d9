# The fit's round trip (issue 12 item 3, tests/regression/test_fit_roundtrip.c): a held-out
# simulation with 5 % noise and the distal 30 % cut is recovered after refinement; the noise x
# truncation table of the limits is printed. Quick scenes in the default suite (label heavy:
# ASan skips its engine runs, test_fit covers the fit code there); the default preset is slow.
if(TARGET archsim_fit)
  archsim_add_test(test_fit_roundtrip SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_fit_roundtrip.c
                   LIBS archsim_fit archsim_engine m LABELS regression heavy TIMEOUT 600)
  add_test(NAME test_fit_roundtrip_default COMMAND test_fit_roundtrip --preset default)
  set_tests_properties(test_fit_roundtrip_default PROPERTIES LABELS "regression;slow" TIMEOUT 7200
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
