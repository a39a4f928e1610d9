# src/campaign unit tests: a table row read from a stored result (strictly decoded, the same
# row as from the result file) and the codec's result <-> columns mapping under it.
archsim_add_test(test_campaign SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_campaign.c
                 LIBS archsim_campaign LABELS unit TIMEOUT 60)
# The cusp surface: branches and folds of continuation paths on constructed tables (issue 10).
archsim_add_test(test_cusp SOURCES unit/test_cusp.c LIBS archsim_campaign LABELS unit TIMEOUT 60)
