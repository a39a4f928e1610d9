# src/exec: who runs the CLI's jobs — the local process pool (architecture.md). Contract in exec.h.
add_library(archsim_exec STATIC exec.c)
target_include_directories(archsim_exec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(archsim_exec PRIVATE archsim_warnings)
