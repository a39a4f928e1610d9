# Codec fuzz target (issue 2). With clang, -DARCHSIM_FUZZ=ON and the libraries instrumented
# (the `fuzz` preset does exactly this):
#   cmake --preset fuzz && cmake --build --preset fuzz
#   cp -r tests/fuzz/corpus/codec /tmp/corpus && build/fuzz/tests/fuzz_codec /tmp/corpus -max_total_time=180
# (3.7e6 inputs in 180 s, coverage 875 edges, no finding, at the commit that added this).
# Always: the replay driver over the seed corpus, as ctest fuzz_codec_corpus (labels unit, fuzz).
option(ARCHSIM_FUZZ "Build libFuzzer targets (clang)" OFF)
archsim_add_fuzz(fuzz_codec SOURCE ${CMAKE_CURRENT_LIST_DIR}/fuzz_codec.c
                 LIBS archsim_codec CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/codec)
