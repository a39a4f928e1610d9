# archsim study accuracy: the numerical helpers against known answers (issue 5).
archsim_add_test(test_study_num SOURCES unit/test_study_num.c LIBS archsim_study LABELS unit
                 TIMEOUT 60)
