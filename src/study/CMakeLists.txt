# src/study: the accuracy study as a library (plan, analysis, outputs), shared by
# `archsim study accuracy` and archsimd's POST /v1/studies (contract in study.h).
add_library(archsim_study STATIC study.c study_json.c study_text.c study_num.c study_vocab.c)
target_include_directories(archsim_study PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(archsim_study PUBLIC archsim_codec PRIVATE archsim_render archsim_warnings m)
