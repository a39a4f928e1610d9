# Test layers are ctest labels: unit, regression, integration, fuzz, slow (see README).
# archsim_add_test(NAME SOURCES f.c... LIBS t... LABELS l... [TIMEOUT s] [ARGS a...])
function(archsim_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS;ARGS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/src/engine)
  target_link_libraries(${name} PRIVATE archsim_warnings ${T_LIBS})
  add_test(NAME ${name} COMMAND ${name} ${T_ARGS})
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}"
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1;ARCHSIM_SOURCE_DIR=${CMAKE_SOURCE_DIR};ARCHSIM_BINARY_DIR=${CMAKE_BINARY_DIR}")
  if(T_TIMEOUT)
    set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  endif()
endfunction()

# archsim_add_fuzz(NAME SOURCE f.c LIBS t... CORPUS dir): with ARCHSIM_FUZZ on and clang, the
# libFuzzer target NAME (ASan + UBSan); otherwise the replay driver over the files in CORPUS as the
# ctest NAME_corpus (labels unit, fuzz), which every build runs.
function(archsim_add_fuzz name)
  cmake_parse_arguments(F "" "SOURCE;CORPUS" "LIBS" ${ARGN})
  file(GLOB corpus ${F_CORPUS}/*)
  if(ARCHSIM_FUZZ AND CMAKE_C_COMPILER_ID MATCHES "Clang")
    add_executable(${name} ${F_SOURCE})
    target_compile_definitions(${name} PRIVATE ARCHSIM_LIBFUZZER=1)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE archsim_warnings ${F_LIBS})
  else()
    archsim_add_test(${name}_corpus SOURCES ${F_SOURCE} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_replay.c LIBS ${F_LIBS} LABELS unit fuzz
                     ARGS ${corpus})
  endif()
endfunction()

# Each module contributes its own tests/<layer>/<module>.cmake so that parallel work does not
# collide in one list.
file(GLOB ARCHSIM_TEST_LISTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cmake)
list(SORT ARCHSIM_TEST_LISTS)
foreach(f ${ARCHSIM_TEST_LISTS})
  include(${f})
endforeach()
