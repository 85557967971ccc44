# The grid code lives in tools/vagus_render (library vagus_grid).
target_link_libraries(test_grid PRIVATE vagus_grid)
