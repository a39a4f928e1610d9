# HTTP request-head fuzz target (issue 14): srv_head_check, the gate's check of every request
# head before libmicrohttpd sees it. With the `fuzz` preset (clang, ARCHSIM_FUZZ=ON):
#   cmake --preset fuzz && cmake --build --preset fuzz
#   cp -r tests/fuzz/corpus/http /tmp/corpus-http
#   build/fuzz/tests/fuzz_http /tmp/corpus-http -max_total_time=120
# (figures in docs/service.md, "Tests and load"). Always: the replay driver over the seed
# corpus, as ctest fuzz_http_corpus (labels unit, fuzz).
if(TARGET archsim_server)
  archsim_add_fuzz(fuzz_http SOURCE ${CMAKE_CURRENT_LIST_DIR}/fuzz_http.c
                   LIBS archsim_server CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/http)
endif()

# Study spec decoder (POST /v1/studies): fuzz_study, the same way; replay as fuzz_study_corpus.
archsim_add_fuzz(fuzz_study SOURCE ${CMAKE_CURRENT_LIST_DIR}/fuzz_study.c
                 LIBS archsim_study archsim_codec CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/study)

# Stored and merged result rows (issue 14 item 10): fuzz_row drives the merge row validator
# (store_result_check), the server's row decoder and every CSV/SVG renderer a decoded row reaches.
#   cp -r tests/fuzz/corpus/row /tmp/corpus-row && build/fuzz/tests/fuzz_row /tmp/corpus-row -max_total_time=120
# Always: the replay driver over the seed corpus, as ctest fuzz_row_corpus (labels unit, fuzz).
archsim_add_fuzz(fuzz_row SOURCE ${CMAKE_CURRENT_LIST_DIR}/fuzz_row.c
                 LIBS archsim_store archsim_render archsim_codec CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/row)
