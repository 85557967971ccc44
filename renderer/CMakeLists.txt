# vagus_renderer: characters, the AU rig, GL contexts (EGL offscreen, GLFW window), shading,
# readback and image output. Knows no BML: it draws a FaceState.
vagus_glob_sources(RENDERER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src)
add_library(vagus_renderer STATIC ${RENDERER_SOURCES})
target_include_directories(vagus_renderer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# FaceState comes from vagus_core, which the realizer shares; the renderer sees nothing else of it.
target_link_libraries(vagus_renderer PUBLIC vagus_core vagus_image glm::glm nlohmann_json::nlohmann_json
  PRIVATE OpenGL::OpenGL OpenGL::EGL glfw meshoptimizer::meshoptimizer Threads::Threads)
vagus_target_defaults(vagus_renderer)
