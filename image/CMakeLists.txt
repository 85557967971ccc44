# vagus_image: the image codecs (PNG through libpng, JPEG through turbojpeg) on vagus_core's
# Image, so that HTTP and the tools encode frames without linking the renderer.
add_library(vagus_image STATIC src/image_io.cpp)
target_include_directories(vagus_image PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vagus_image PUBLIC vagus_core PRIVATE PNG::PNG PkgConfig::TURBOJPEG)
vagus_target_defaults(vagus_image)
