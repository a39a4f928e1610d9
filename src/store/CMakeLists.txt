# src/store: SQLite result cache and job queue (issue 4). Contract in store.h.
add_library(archsim_store STATIC store.c)
target_include_directories(archsim_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(archsim_store PUBLIC SQLite::SQLite3 PRIVATE archsim_warnings)
