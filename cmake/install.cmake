# cmake/install.cmake — what `cmake --install` puts in the prefix (docs/library.md):
#   bin/archsim, bin/archsimd
#   include/archsim/arch.h                    the engine's public header
#   lib/libarchsim_engine.a                   the engine (static)
#   lib/pkgconfig/archsim-engine.pc           pkg-config, relocatable (${pcfiledir})
#   lib/cmake/archsim/archsimConfig.cmake     find_package(archsim) -> archsim::engine
# The engine is a static library, so its consumers link SUNDIALS (CVODE) and LAPACK/BLAS
# themselves: the CMake package finds them with find_dependency, the .pc lists them in Libs.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(ARCHSIM_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/archsim)

set_target_properties(archsim_engine PROPERTIES EXPORT_NAME engine)
install(TARGETS archsim_engine EXPORT archsimTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${CMAKE_SOURCE_DIR}/src/engine/arch.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/archsim)
foreach(prog archsim archsimd)
  if(TARGET ${prog})
    install(TARGETS ${prog} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

install(EXPORT archsimTargets NAMESPACE archsim:: FILE archsimTargets.cmake
        DESTINATION ${ARCHSIM_CMAKE_DIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/archsimConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/archsimConfig.cmake
                              INSTALL_DESTINATION ${ARCHSIM_CMAKE_DIR}
                              PATH_VARS CMAKE_INSTALL_BINDIR)
# 0.x: a minor release may change the API, so only the same major.minor is compatible.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/archsimConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/archsimConfig.cmake ${CMAKE_BINARY_DIR}/archsimConfigVersion.cmake
        DESTINATION ${ARCHSIM_CMAKE_DIR})

# pkg-config: the prefix is found from the .pc's own place, so the tree can be moved or
# installed with `cmake --install --prefix` anywhere. LAPACK/BLAS are written as the libraries
# FindLAPACK/FindBLAS chose (-L<dir> -l<name>; no -L for the compiler's own directories).
file(RELATIVE_PATH ARCHSIM_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" ARCHSIM_PC_TO_PREFIX "${ARCHSIM_PC_TO_PREFIX}")
set(ARCHSIM_PC_DEPS
    "-lsundials_cvode -lsundials_nvecserial -lsundials_sunmatrixdense -lsundials_sunlinsoldense")
set(_archsim_seen_dirs ${CMAKE_C_IMPLICIT_LINK_DIRECTORIES})
list(REMOVE_DUPLICATES LAPACK_LIBRARIES)
foreach(lib ${LAPACK_LIBRARIES} ${BLAS_LIBRARIES})
  if(IS_ABSOLUTE "${lib}")
    get_filename_component(dir "${lib}" DIRECTORY)
    get_filename_component(name "${lib}" NAME_WE)
    string(REGEX REPLACE "^lib" "" name "${name}")
    if(NOT dir IN_LIST _archsim_seen_dirs)
      string(APPEND ARCHSIM_PC_DEPS " -L${dir}")
      list(APPEND _archsim_seen_dirs "${dir}")
    endif()
    set(flag "-l${name}")
  else()
    set(flag "${lib}")
  endif()
  string(FIND " ${ARCHSIM_PC_DEPS} " " ${flag} " pos)
  if(pos EQUAL -1)
    string(APPEND ARCHSIM_PC_DEPS " ${flag}")
  endif()
endforeach()
string(APPEND ARCHSIM_PC_DEPS " -lm")
configure_file(${CMAKE_CURRENT_LIST_DIR}/archsim-engine.pc.in
               ${CMAKE_BINARY_DIR}/archsim-engine.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/archsim-engine.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
