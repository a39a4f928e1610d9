# src/exec: who runs the jobs — the local process pool (exec.h) and Slurm's commands
# (slurm.h: submit arrays, cancel, read states) (docs/architecture.md).
add_library(archsim_exec STATIC exec.c slurm.c)
target_include_directories(archsim_exec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(archsim_exec PRIVATE archsim_warnings)
