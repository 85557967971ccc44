# vagus-render: plays a BML file in virtual time and writes a still, a PNG sequence or an MP4.
add_executable(vagus_render main.cpp render_job.cpp)
set_target_properties(vagus_render PROPERTIES OUTPUT_NAME vagus-render)
target_include_directories(vagus_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vagus_render PRIVATE vagus_realizer vagus_renderer Threads::Threads)
vagus_target_defaults(vagus_render)
