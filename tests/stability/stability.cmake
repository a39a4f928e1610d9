# The hard-case suite: one ctest per case; the slow_ cases carry the `slow` label
# (ctest --preset slow, or build/release/tests/test_stability --all).
add_executable(test_stability stability/test_stability.c)
target_include_directories(test_stability PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/src/engine)
target_link_libraries(test_stability PRIVATE archsim_warnings archsim_engine archsim_codec BLAS::BLAS)
foreach(c corner_low corner_high corner_mixed wrap_towards_head nearly_straight touching_start
          tight_tolerance fig1_refine segment_repulsion_high)
  add_test(NAME stability_${c} COMMAND test_stability ${c})
  set_tests_properties(stability_${c} PROPERTIES LABELS "stability;regression" TIMEOUT 900
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endforeach()
foreach(c 0000 0001 0010 0011 0100 0101 0110 0111 1000 1001 1010 1011 1100 1101 1110 1111)
  add_test(NAME stability_slow_corner_${c} COMMAND test_stability slow_corner_${c})
  set_tests_properties(stability_slow_corner_${c} PROPERTIES LABELS "stability;slow" TIMEOUT 1800
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endforeach()
foreach(c slow_wrap_default slow_fine_q160 slow_segment_repulsion_mixed slow_segment_wrap)
  add_test(NAME stability_${c} COMMAND test_stability ${c})
  set_tests_properties(stability_${c} PROPERTIES LABELS "stability;slow" TIMEOUT 7200
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endforeach()
