# archsim sweep --slurm against a real single-node Slurm the test starts itself
# (scripts/slurm-local.sh) and stops (issue 12 item 2). SKIP (77) without root or without the
# Slurm binaries; scripts/install-deps.sh installs them, so CI runs it.
if(TARGET archsim AND ARCHSIM_BUILD_SERVER)
  add_test(NAME slurm_sweep
           COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/test_slurm.sh $<TARGET_FILE:archsim> ${CMAKE_SOURCE_DIR})
  set_tests_properties(slurm_sweep PROPERTIES LABELS "integration;slurm" TIMEOUT 300
                       SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
# archsimd --executor slurm (as archsim serve): jobs over HTTP as array tasks, scancel, cancel.
if(TARGET archsim AND ARCHSIM_BUILD_SERVER)
  add_test(NAME slurm_daemon
           COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/test_slurm.sh $<TARGET_FILE:archsim> ${CMAKE_SOURCE_DIR} daemon)
  set_tests_properties(slurm_daemon PROPERTIES LABELS "integration;slurm;tsan" TIMEOUT 300
                       SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
# archsimd --executor slurm: progress from the tasks; kill -9 and a restart that adopts them.
if(TARGET archsim AND ARCHSIM_BUILD_SERVER)
  add_test(NAME slurm_restart
           COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/test_slurm.sh $<TARGET_FILE:archsim> ${CMAKE_SOURCE_DIR} restart)
  set_tests_properties(slurm_restart PROPERTIES LABELS "integration;slurm;tsan" TIMEOUT 400
                       SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
# A task past its time limit (label slow: Slurm's limits are whole minutes, ~100 s).
if(TARGET archsim AND ARCHSIM_BUILD_SERVER)
  add_test(NAME slurm_timeout
           COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/test_slurm.sh $<TARGET_FILE:archsim> ${CMAKE_SOURCE_DIR} timeout)
  set_tests_properties(slurm_timeout PROPERTIES LABELS "integration;slurm;slow" TIMEOUT 400
                       SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
