# The hard-case suite: one ctest per case; the slow_ cases carry the `slow` label
# (ctest --preset slow, or build/release/tests/test_stability --all). Each case asserts its
# expected outcome from the table `expected` in test_stability.c; the cases whose expected
# outcome is a known finding (an artefact named in that table and in docs/engine.md) also carry
# the label known_finding — they pass while the finding reproduces and fail when it changes
# (stability_table checks that this list and the table agree).
set(ARCHSIM_STABILITY_FINDINGS corner_high corner_mixed wrap_towards_head segment_repulsion_high
    slow_corner_0010 slow_corner_0011 slow_corner_0110 slow_corner_0111 slow_corner_1010
    slow_corner_1011 slow_corner_1110 slow_corner_1111 slow_wrap_default
    slow_segment_repulsion_mixed slow_segment_wrap)
add_executable(test_stability stability/test_stability.c)
target_include_directories(test_stability PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/src/engine)
target_link_libraries(test_stability PRIVATE archsim_warnings archsim_engine archsim_codec BLAS::BLAS)
add_test(NAME stability_table COMMAND test_stability --check-table ${ARCHSIM_STABILITY_FINDINGS})
set_tests_properties(stability_table PROPERTIES LABELS "stability;unit")
function(archsim_stability_case c labels timeout)
  if(c IN_LIST ARCHSIM_STABILITY_FINDINGS)
    list(APPEND labels known_finding)
  endif()
  add_test(NAME stability_${c} COMMAND test_stability ${c})
  set_tests_properties(stability_${c} PROPERTIES LABELS "${labels}" TIMEOUT ${timeout}
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endfunction()
foreach(c corner_low corner_high corner_mixed wrap_towards_head nearly_straight touching_start
          tight_tolerance segment_repulsion_high)
  archsim_stability_case(${c} "stability;regression" 900)
endforeach()
archsim_stability_case(fig1_refine "stability;regression;heavy" 900) # heavy: see regression.cmake
foreach(c 0000 0001 0010 0011 0100 0101 0110 0111 1000 1001 1010 1011 1100 1101 1110 1111)
  archsim_stability_case(slow_corner_${c} "stability;slow" 3600)
endforeach()
foreach(c slow_wrap_default slow_fine_q160 slow_segment_repulsion_mixed slow_segment_wrap)
  archsim_stability_case(${c} "stability;slow" 7200)
endforeach()
