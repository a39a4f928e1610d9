# src/server: archsimd (issue 4). libarchsim_server holds everything but main(), so that
# `archsim serve` (src/cli) runs the same daemon.
# The dashboard's page and assets (dashboard/), compiled in as byte arrays (dashboard.c serves
# them); edited assets are embedded again at the next build.
set(ARCHSIM_DASHBOARD_ASSETS ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/index.html
    ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/dashboard.js
    ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/dashboard.css
    ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/favicon.svg)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/dashboard_assets.c
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/dashboard_assets.c
          "-DINPUTS=${ARCHSIM_DASHBOARD_ASSETS}" -P ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
  DEPENDS ${ARCHSIM_DASHBOARD_ASSETS} ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
  COMMENT "Embedding the dashboard assets" VERBATIM)
add_library(archsim_server STATIC main.c pool.c job.c dbpool.c metrics.c http.c api.c plots.c
            stream.c reply.c query.c head.c gate.c limits.c
            studies.c chains.c sweeps.c fits.c campaign.c kinds.c slurm_exec.c dashboard.c
            ${CMAKE_CURRENT_BINARY_DIR}/dashboard_assets.c)
target_include_directories(archsim_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(archsim_server PRIVATE ARCHSIM_BUILD="${ARCHSIM_GIT_DESCRIBE}")
target_link_libraries(archsim_server
  PUBLIC archsim_store archsim_codec archsim_render archsim_study archsim_campaign archsim_fit Threads::Threads
  PRIVATE archsim_warnings archsim_exec PkgConfig::MHD BLAS::BLAS m)

add_executable(archsimd archsimd.c)
target_link_libraries(archsimd PRIVATE archsim_server archsim_warnings)
