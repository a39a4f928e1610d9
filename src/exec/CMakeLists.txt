# src/exec: who runs the jobs — the local process pool (exec.h), Slurm's commands (slurm.h:
# submit arrays, cancel, read states) and, with the store, the Slurm task protocol
# (slurm_task.h: a daemon job's files, one run into a database shard) (docs/architecture.md).
add_library(archsim_exec STATIC exec.c slurm.c)
target_include_directories(archsim_exec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(archsim_exec PRIVATE archsim_warnings)
if(ARCHSIM_BUILD_SERVER)
  target_sources(archsim_exec PRIVATE slurm_task.c)
  target_link_libraries(archsim_exec PUBLIC archsim_store archsim_codec)
endif()
