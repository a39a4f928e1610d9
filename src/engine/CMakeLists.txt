# libarchsim_engine: the numerics. Pure C, no I/O (checked by tests/unit/engine_purity).
file(GLOB ARCH_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(archsim_engine STATIC ${ARCH_ENGINE_SOURCES})
target_include_directories(archsim_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(archsim_engine PRIVATE ARCH_VERSION_STRING="${PROJECT_VERSION}")
target_link_libraries(archsim_engine
  PRIVATE archsim_warnings SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense
          SUNDIALS::sunlinsoldense LAPACK::LAPACK BLAS::BLAS
  PUBLIC m)
