# Codec unit tests (issue 2): scene decoding and errors, canonical text, cache key, result JSON.
archsim_add_test(test_codec SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_codec.c
                 LIBS archsim_codec PkgConfig::NETTLE LABELS unit TIMEOUT 300)
target_include_directories(test_codec PRIVATE ${CMAKE_SOURCE_DIR}/src/codec)
# Continuation (issue 10): the child's state and its lineage in the cache key, the refusals.
archsim_add_test(test_continue SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_continue.c
                 LIBS archsim_codec LABELS unit TIMEOUT 60)
