# libarchsim_engine: the numerics. Pure C, no I/O (checked by tests/unit/engine_purity).
file(GLOB ARCH_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(archsim_engine STATIC ${ARCH_ENGINE_SOURCES})
# Installed as <prefix>/include/archsim/arch.h (cmake/install.cmake): consumers write
# #include <archsim/arch.h>.
target_include_directories(archsim_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                           $<INSTALL_INTERFACE:include>)
target_compile_definitions(archsim_engine PRIVATE ARCH_VERSION_STRING="${PROJECT_VERSION}")
# The assembly's kernel loops (kernels.c, head.c) are written for the auto-vectoriser: sqrt
# without errno and no floating-point traps (the engine reads neither errno nor the FP
# exception flags; no value changes), so that sqrt and selects do not block it, and the
# vectoriser's dynamic cost model (a GCC flag; clang, used by the fuzz preset, has none), so
# that loops with a remainder are vectorised at -O2. None of these reorders floating-point
# operations (ISO C mode keeps -ffp-contract=off; no -ffast-math), so the values are those of the
# scalar code.
target_compile_options(archsim_engine PRIVATE -fno-math-errno -fno-trapping-math
                       $<$<NOT:$<CONFIG:Debug>>:-ftree-vectorize>
                       $<$<AND:$<NOT:$<CONFIG:Debug>>,$<C_COMPILER_ID:GNU>>:-fvect-cost-model=dynamic>)
target_link_libraries(archsim_engine
  PRIVATE $<BUILD_INTERFACE:archsim_warnings> SUNDIALS::cvode SUNDIALS::nvecserial
          SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense LAPACK::LAPACK BLAS::BLAS
  PUBLIC m)
