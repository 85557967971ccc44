# tests/layering: the module rules of docs/ARCHITECTURE.md against the build's own target graph.
# The graph comes from a scratch configure of this source tree with --graphviz (no compiling),
# with this tree's options that change the graph.
add_test(NAME layering.ModulesKeepTheirLayers
         COMMAND ${CMAKE_COMMAND}
                 -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                 -DSCRATCH_DIR=${CMAKE_CURRENT_BINARY_DIR}/layering-graph
                 -DGL_TESTS=${VAGUS_BUILD_GL_TESTS}
                 -P ${CMAKE_CURRENT_LIST_DIR}/run_check.cmake)
set_tests_properties(layering.ModulesKeepTheirLayers PROPERTIES LABELS layering TIMEOUT 300)
