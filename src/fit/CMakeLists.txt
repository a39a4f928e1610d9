# src/fit: fitting a tracked cell against the result database (issue 12 item 3), shared by
# `archsim fit` and archsimd's /v1/fits. The maths and the input tables are fit.h; the database
# search, refinement scenes and outputs fit_search.h.
add_library(archsim_fit STATIC fit_csv.c fit_curvature.c fit_score.c fit_search.c)
target_include_directories(archsim_fit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(archsim_fit PUBLIC archsim_store archsim_codec archsim_render PRIVATE archsim_warnings m)
