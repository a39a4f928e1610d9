# bench/: programs printing figures and ratios; never timed assertions. Run from the build
# tree, e.g. build/release/bench/bench_engine.
file(GLOB ARCHSIM_BENCH_LISTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${ARCHSIM_BENCH_LISTS})
  include(${f})
endforeach()
add_executable(bench_engine bench_engine.c)
target_include_directories(bench_engine PRIVATE ${CMAKE_SOURCE_DIR}/src/engine)
target_link_libraries(bench_engine PRIVATE archsim_warnings archsim_engine BLAS::BLAS)
add_executable(bench_effects bench_effects.c)
target_link_libraries(bench_effects PRIVATE archsim_warnings archsim_engine BLAS::BLAS)
add_executable(bench_rhs bench_rhs.c)
target_include_directories(bench_rhs PRIVATE ${CMAKE_SOURCE_DIR}/src/engine)
target_link_libraries(bench_rhs PRIVATE archsim_warnings archsim_engine BLAS::BLAS)
