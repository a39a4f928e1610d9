# archsim study accuracy: the numerical helpers against known answers (issue 5).
archsim_add_test(test_study_num SOURCES unit/test_study_num.c ${CMAKE_SOURCE_DIR}/src/cli/study_num.c
                 LIBS archsim_engine LABELS unit TIMEOUT 60)
target_include_directories(test_study_num PRIVATE ${CMAKE_SOURCE_DIR}/src/cli)
