# Engine unit tests: one small program per subsystem.
archsim_add_test(test_kernels SOURCES unit/test_kernels.c LIBS archsim_engine LABELS unit)
archsim_add_test(test_nearest SOURCES unit/test_nearest.c LIBS archsim_engine LABELS unit TIMEOUT 600)
archsim_add_test(test_arch_law SOURCES unit/test_arch_law.c LIBS archsim_engine LABELS unit)
archsim_add_test(test_failures SOURCES unit/test_failures.c LIBS archsim_engine LABELS unit TIMEOUT 600)
archsim_add_test(test_effects SOURCES unit/test_effects.c LIBS archsim_engine LABELS unit TIMEOUT 600)
archsim_add_test(test_repulsion SOURCES unit/test_repulsion.c LIBS archsim_engine LABELS unit TIMEOUT 600)
archsim_add_test(test_events SOURCES unit/test_events.c LIBS archsim_engine LABELS unit)
