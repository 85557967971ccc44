# vagus-render: plays a BML file in virtual time and writes a still, a PNG sequence or an MP4
# (with the speech as its audio track, through vagus_media).
# vagus_grid: stimulus sets (grid.h, docs/STIMULI.md), shared by vagus-render, tests/grid,
# tests/gl_grid and bench/stimuli.cpp.
add_library(vagus_grid STATIC grid_read.cpp grid_yaml.cpp grid_items.cpp grid_manifest.cpp grid_render.cpp)
target_include_directories(vagus_grid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vagus_grid PUBLIC vagus_realizer vagus_renderer vagus_media)
# YAML grids (libyaml-cpp-dev), converted into the JSON tree the grid reader validates.
find_package(yaml-cpp REQUIRED)
target_link_libraries(vagus_grid PRIVATE yaml-cpp OpenSSL::Crypto)
vagus_target_defaults(vagus_grid)

add_executable(vagus_render main.cpp render_job.cpp)
set_target_properties(vagus_render PROPERTIES OUTPUT_NAME vagus-render)
target_include_directories(vagus_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vagus_render PRIVATE vagus_grid vagus_media vagus_realizer vagus_renderer vagus_cli
                      Threads::Threads)
vagus_target_defaults(vagus_render)
