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

# Each module contributes its own tests/<layer>/<module>.cmake so that parallel work does not
# collide in one list.
file(GLOB ARCHSIM_TEST_LISTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cmake)
list(SORT ARCHSIM_TEST_LISTS)
foreach(f ${ARCHSIM_TEST_LISTS})
  include(${f})
endforeach()
