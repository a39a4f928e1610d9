# Store unit tests (issue 4): label unit, and tsan (the store is used from many threads).
if(TARGET archsim_store)
  archsim_add_test(test_store SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_store.c
                   LIBS archsim_store Threads::Threads LABELS unit tsan TIMEOUT 120)
endif()
