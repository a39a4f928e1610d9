file(GLOB ARCH_CODEC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(archsim_codec STATIC ${ARCH_CODEC_SOURCES})
target_include_directories(archsim_codec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(archsim_codec PUBLIC archsim_engine PkgConfig::JANSSON
                      PRIVATE archsim_warnings PkgConfig::NETTLE)
