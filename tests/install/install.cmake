# `cmake --install` into a temporary prefix, then examples/library built against the installed
# tree with pkg-config + the C compiler and with find_package(archsim), and run (issue 12).
if(TARGET archsim AND TARGET archsimd)
  add_test(NAME test_install
           COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/test_install.sh ${CMAKE_BINARY_DIR}
                   ${CMAKE_SOURCE_DIR} ${CMAKE_COMMAND} ${CMAKE_C_COMPILER})
  set_tests_properties(test_install PROPERTIES LABELS "integration;install" TIMEOUT 300
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
