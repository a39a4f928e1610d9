# Engine analysis: beat tracker, metrics, SVG and CSV writers on synthetic trajectories.
archsim_add_test(test_analysis SOURCES unit/test_analysis.c
                 LIBS archsim_engine LABELS unit TIMEOUT 120)
