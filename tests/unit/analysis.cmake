# Engine analysis (beat tracker, metrics) and src/render (SVG, CSV) on synthetic trajectories.
archsim_add_test(test_analysis SOURCES unit/test_analysis.c
                 LIBS archsim_render LABELS unit TIMEOUT 120)
# CASA kinematics (metrics.casa) on synthetic head tracks with closed-form answers.
archsim_add_test(test_casa SOURCES unit/test_casa.c
                 LIBS archsim_engine LABELS unit TIMEOUT 60)
