# archsim study accuracy: the numerical helpers against known answers (issue 5).
archsim_add_test(test_study_num SOURCES unit/test_study_num.c LIBS archsim_study LABELS unit
                 TIMEOUT 60)
# src/study: spec decoding and its errors, canonical text and key, the plan, the analysis
# without data.
archsim_add_test(test_study_lib SOURCES unit/test_study.c LIBS archsim_study LABELS unit
                 TIMEOUT 60)
