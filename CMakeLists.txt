cmake_minimum_required(VERSION 3.25)
project(archsim VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ARCHSIM_BUILD_TESTS "Build the test programs" ON)
option(ARCHSIM_BUILD_BENCH "Build the bench/ programs" ON)
option(ARCHSIM_BUILD_SERVER "Build the store, the daemon and the service parts of the CLI" ON)

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(SUNDIALS 6.4 REQUIRED CONFIG
             COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
set(BLA_VENDOR OpenBLAS)
find_package(BLAS REQUIRED)
find_package(LAPACK REQUIRED)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(NETTLE REQUIRED IMPORTED_TARGET nettle)
if(ARCHSIM_BUILD_SERVER)
  pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd>=0.9.71)
  find_package(SQLite3 REQUIRED)
endif()

# Warnings live here as an interface target so that presets only choose
# whether they are errors (ARCHSIM_WERROR) and which sanitizers run.
option(ARCHSIM_WERROR "Treat warnings as errors" OFF)
add_library(archsim_warnings INTERFACE)
target_compile_options(archsim_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes
  -Wno-unused-parameter
  $<$<BOOL:${ARCHSIM_WERROR}>:-Werror>)

# -DARCHSIM_GIT_DESCRIBE=NAME names the build where the sources have no .git (docker/Dockerfile).
if(NOT ARCHSIM_GIT_DESCRIBE)
  find_package(Git QUIET)
  if(GIT_FOUND)
    execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty
                    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                    OUTPUT_VARIABLE ARCHSIM_GIT_DESCRIBE
                    OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  endif()
  if(NOT ARCHSIM_GIT_DESCRIBE)
    set(ARCHSIM_GIT_DESCRIBE "unknown")
  endif()
endif()

add_subdirectory(src/engine)
add_subdirectory(src/codec)
add_subdirectory(src/render)
add_subdirectory(src/exec)
add_subdirectory(src/study)
add_subdirectory(src/campaign)
if(ARCHSIM_BUILD_SERVER)
  add_subdirectory(src/store)
  add_subdirectory(src/fit)
  add_subdirectory(src/server)
endif()
add_subdirectory(src/cli)
include(cmake/install.cmake)

if(ARCHSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ARCHSIM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
