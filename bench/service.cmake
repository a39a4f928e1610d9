# bench/load_get: concurrent keep-alive GETs of a cached result against archsimd (issue 4).
# Not a test. Run e.g.  build/release/bench/load_get build/release/src/server/archsimd --clients 64
# Needs libcurl (libcurl4-openssl-dev); skipped without it.
if(TARGET archsimd)
  pkg_check_modules(CURL QUIET IMPORTED_TARGET libcurl)
  if(CURL_FOUND)
    add_executable(load_get ${CMAKE_CURRENT_LIST_DIR}/load_get.c)
    target_link_libraries(load_get PRIVATE archsim_warnings PkgConfig::CURL PkgConfig::JANSSON
                          Threads::Threads)
    add_dependencies(load_get archsimd)
  else()
    message(STATUS "libcurl not found: bench/load_get is not built")
  endif()
endif()
