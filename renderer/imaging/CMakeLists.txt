# pbls::imaging — float images, EXR/PNG I/O with atomic writes (OpenImageIO),
# display transforms (OpenColorIO, with a shipped config) and the noise-aware
# image comparison behind `pbls diff` and the render regression tests.

# The shipped OCIO config is compiled into the library, so a program finds it
# without the source tree. The generated source is rebuilt whenever the
# config changes.
set(PBLS_OCIO_CONFIG ${CMAKE_CURRENT_SOURCE_DIR}/ocio/config.ocio)
set(PBLS_OCIO_CONFIG_CPP ${CMAKE_CURRENT_BINARY_DIR}/shipped_ocio_config.cpp)
add_custom_command(
  OUTPUT ${PBLS_OCIO_CONFIG_CPP}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${PBLS_OCIO_CONFIG} -DOUTPUT=${PBLS_OCIO_CONFIG_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_ocio_config.cmake
  DEPENDS ${PBLS_OCIO_CONFIG} ${CMAKE_CURRENT_SOURCE_DIR}/embed_ocio_config.cmake
  COMMENT "Embedding the shipped OpenColorIO config"
  VERBATIM)

add_library(pbls_imaging STATIC
  image_io.cpp
  color.cpp
  statistics.cpp
  image_diff.cpp
  diff_image.cpp
  plot.cpp
  ${PBLS_OCIO_CONFIG_CPP}
)
add_library(pbls::imaging ALIAS pbls_imaging)
target_include_directories(pbls_imaging
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbls_imaging
  PUBLIC pbls::base
  PRIVATE PkgConfig::OIIO PkgConfig::OCIO TBB::tbb pbls_options)
