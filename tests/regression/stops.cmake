# Every stop reason of a run provoked on purpose on cheap scenes (issue 3).
archsim_add_test(test_stops SOURCES regression/test_stops.c LIBS archsim_engine LABELS regression TIMEOUT 600)
