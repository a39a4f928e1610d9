# src/store: SQLite result cache and job queue (issue 4). Contract in store.h; rows to and from
# the codec's result in store_codec.h; the files by concern behind store_int.h (listed there).
add_library(archsim_store STATIC
    store_core.c store_open.c store_jobs.c store_results.c store_runs.c store_studies.c
    store_chains.c store_campaigns.c store_maint.c store_codec.c)
target_include_directories(archsim_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(archsim_store PUBLIC SQLite::SQLite3 archsim_codec PRIVATE archsim_warnings)
