archsim_add_test(test_relax SOURCES regression/test_relax.c LIBS archsim_engine LABELS regression TIMEOUT 600)
