archsim_add_test(test_relax SOURCES regression/test_relax.c LIBS archsim_engine LABELS regression TIMEOUT 600)
archsim_add_test(test_statics SOURCES regression/test_statics.c LIBS archsim_engine LABELS regression TIMEOUT 900)
archsim_add_test(test_beat SOURCES regression/test_beat.c LIBS archsim_engine LABELS regression TIMEOUT 1200)
archsim_add_test(test_reference SOURCES regression/test_reference.c LIBS archsim_engine LABELS regression TIMEOUT 600)
