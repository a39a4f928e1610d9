# HTTP request-head fuzz target (issue 14): srv_head_check, the gate's check of every request
# head before libmicrohttpd sees it. With the `fuzz` preset (clang, ARCHSIM_FUZZ=ON):
#   cmake --preset fuzz && cmake --build --preset fuzz
#   cp -r tests/fuzz/corpus/http /tmp/corpus-http
#   build/fuzz/tests/fuzz_http /tmp/corpus-http -max_total_time=120
# (figures in docs/service.md, "Tests and load"). Always: the replay driver over the seed
# corpus, as ctest fuzz_http_corpus (labels unit, fuzz).
if(TARGET archsim_server)
  file(GLOB ARCHSIM_HTTP_CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/http/*)
  if(ARCHSIM_FUZZ AND CMAKE_C_COMPILER_ID MATCHES "Clang")
    add_executable(fuzz_http ${CMAKE_CURRENT_LIST_DIR}/fuzz_http.c)
    target_compile_definitions(fuzz_http PRIVATE ARCHSIM_LIBFUZZER=1)
    target_compile_options(fuzz_http PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(fuzz_http PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(fuzz_http PRIVATE archsim_warnings archsim_server)
  else()
    archsim_add_test(fuzz_http_corpus SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_http.c
                     LIBS archsim_server LABELS unit fuzz ARGS ${ARCHSIM_HTTP_CORPUS})
  endif()
endif()

# Study spec decoder (POST /v1/studies): fuzz_study, the same way; replay as fuzz_study_corpus.
file(GLOB ARCHSIM_STUDY_CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/study/*)
if(ARCHSIM_FUZZ AND CMAKE_C_COMPILER_ID MATCHES "Clang")
  add_executable(fuzz_study ${CMAKE_CURRENT_LIST_DIR}/fuzz_study.c)
  target_compile_definitions(fuzz_study PRIVATE ARCHSIM_LIBFUZZER=1)
  target_compile_options(fuzz_study PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_study PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_study PRIVATE archsim_warnings archsim_study archsim_codec)
else()
  archsim_add_test(fuzz_study_corpus SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_study.c
                   LIBS archsim_study archsim_codec LABELS unit fuzz ARGS ${ARCHSIM_STUDY_CORPUS})
endif()
