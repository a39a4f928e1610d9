# libarchsim_engine: the numerics. Pure C, no I/O (checked by tests/unit/engine_purity).
file(GLOB ARCH_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(archsim_engine STATIC ${ARCH_ENGINE_SOURCES})
# Installed as <prefix>/include/archsim/arch.h (cmake/install.cmake): consumers write
# #include <archsim/arch.h>.
target_include_directories(archsim_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                           $<INSTALL_INTERFACE:include>)
target_compile_definitions(archsim_engine PRIVATE ARCH_VERSION_STRING="${PROJECT_VERSION}")
target_link_libraries(archsim_engine
  PRIVATE $<BUILD_INTERFACE:archsim_warnings> SUNDIALS::cvode SUNDIALS::nvecserial
          SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense LAPACK::LAPACK BLAS::BLAS
  PUBLIC m)
