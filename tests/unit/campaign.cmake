# src/campaign unit tests: a table row read from a stored result (strictly decoded, the same
# row as from the result file) and the codec's result <-> columns mapping under it.
archsim_add_test(test_campaign SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_campaign.c
                 LIBS archsim_campaign LABELS unit TIMEOUT 60)
