# Codec bench (issue 2): result JSON speed for a large run.
add_executable(bench_codec ${CMAKE_CURRENT_LIST_DIR}/bench_codec.c)
target_link_libraries(bench_codec PRIVATE archsim_warnings archsim_codec)
