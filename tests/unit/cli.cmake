# Command-line tests (issue 2): exit codes and messages of archsim, and docs/scene.md in step
# with `archsim fields --markdown`.
if(TARGET archsim)
  add_test(NAME test_cli COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/test_cli.sh $<TARGET_FILE:archsim>
                                    ${CMAKE_SOURCE_DIR})
  add_test(NAME test_scene_doc COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/scene_doc.sh
                                         $<TARGET_FILE:archsim> ${CMAKE_SOURCE_DIR}/docs/scene.md)
  set_tests_properties(test_cli test_scene_doc PROPERTIES LABELS unit TIMEOUT 300
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
