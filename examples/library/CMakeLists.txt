# A project that links the installed engine through its CMake package (docs/library.md):
#   cmake -S examples/library -B build-beat -DCMAKE_PREFIX_PATH=<install prefix>
#   cmake --build build-beat && build-beat/beat
cmake_minimum_required(VERSION 3.25)
project(archsim_beat_example LANGUAGES C)

find_package(archsim 0.1 REQUIRED)

add_executable(beat beat.c)
target_link_libraries(beat PRIVATE archsim::engine)
