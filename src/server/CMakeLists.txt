# src/server: archsimd (issue 4). libarchsim_server holds everything but main(), so that
# `archsim serve` (src/cli) runs the same daemon.
add_library(archsim_server STATIC main.c pool.c dbpool.c metrics.c http.c api.c analysis.c stream.c
            reply.c query.c head.c gate.c limits.c
            studies.c chains.c)
target_include_directories(archsim_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(archsim_server PRIVATE ARCHSIM_BUILD="${ARCHSIM_GIT_DESCRIBE}")
target_link_libraries(archsim_server
  PUBLIC archsim_store archsim_codec archsim_render archsim_study Threads::Threads
  PRIVATE archsim_warnings PkgConfig::MHD BLAS::BLAS m)

add_executable(archsimd archsimd.c)
target_link_libraries(archsimd PRIVATE archsim_server archsim_warnings)
