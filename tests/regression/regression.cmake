# Label heavy: long runs of engine paths the other tests already cover; the release suite runs
# them, the ASan + UBSan suite leaves them out to keep the default suite short.
archsim_add_test(test_relax SOURCES regression/test_relax.c LIBS archsim_engine LABELS regression TIMEOUT 600)
archsim_add_test(test_statics SOURCES regression/test_statics.c LIBS archsim_engine LABELS regression TIMEOUT 900)
archsim_add_test(test_beat SOURCES regression/test_beat.c LIBS archsim_engine LABELS regression heavy TIMEOUT 1200)
archsim_add_test(test_reference SOURCES regression/test_reference.c LIBS archsim_engine LABELS regression TIMEOUT 600)
archsim_add_test(test_presets SOURCES regression/test_presets.c LIBS archsim_engine BLAS::BLAS LABELS regression heavy TIMEOUT 900 ARGS fast default)
archsim_add_test(test_presets_accurate SOURCES regression/test_presets.c LIBS archsim_engine BLAS::BLAS LABELS slow TIMEOUT 7200 ARGS accurate)
