# The grid code lives in tools/vagus_render (library vagus_grid).
target_link_libraries(test_gl_grid PRIVATE vagus_grid)

# vagus-render's grid commands end to end: a dry run lists the tiny example's items and
# writes nothing; a run renders them, and an item's BML alone renders the same bytes; a bad
# grid file exits with status 2 and names the problem.
add_test(NAME vagus_render.grid_cli
         COMMAND ${CMAKE_COMMAND} -DRENDER=$<TARGET_FILE:vagus_render>
                 -DGRID=${CMAKE_SOURCE_DIR}/examples/grids/tiny.json
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/vagus_render.grid_cli
                 -P ${CMAKE_CURRENT_LIST_DIR}/grid_cli_check.cmake)
set_tests_properties(vagus_render.grid_cli PROPERTIES LABELS gl_grid TIMEOUT 300)
