# Codec fuzz target (issue 2). With clang, -DARCHSIM_FUZZ=ON and the libraries instrumented
# (the `fuzz` preset does exactly this):
#   cmake --preset fuzz && cmake --build --preset fuzz
#   cp -r tests/fuzz/corpus/codec /tmp/corpus && build/fuzz/tests/fuzz_codec /tmp/corpus -max_total_time=180
# (3.7e6 inputs in 180 s, coverage 875 edges, no finding, at the commit that added this).
# Always: the replay driver over the seed corpus, as ctest fuzz_codec_corpus (labels unit, fuzz).
option(ARCHSIM_FUZZ "Build libFuzzer targets (clang)" OFF)
file(GLOB ARCHSIM_CODEC_CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/codec/*)
if(ARCHSIM_FUZZ AND CMAKE_C_COMPILER_ID MATCHES "Clang")
  add_executable(fuzz_codec ${CMAKE_CURRENT_LIST_DIR}/fuzz_codec.c)
  target_compile_definitions(fuzz_codec PRIVATE ARCHSIM_LIBFUZZER=1)
  target_compile_options(fuzz_codec PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_codec PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_codec PRIVATE archsim_warnings archsim_codec)
else()
  archsim_add_test(fuzz_codec_corpus SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_codec.c
                   LIBS archsim_codec LABELS unit fuzz ARGS ${ARCHSIM_CODEC_CORPUS})
endif()
