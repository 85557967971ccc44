# The judge (label `perception`): vagus-render renders the expression bundles and face-api's
# detector and expression net (tests/perception/package.json, installed with `npm ci` there by
# scripts/setup.sh) judge them on the tfjs WASM backend. Skipped, with the reason, when node or
# the package is missing. perception.grid renders and judges 208 images (about 4 minutes).
find_program(VAGUS_NODE node)
if(VAGUS_NODE AND TARGET vagus_render)
  foreach(part bundles grid)
    add_test(NAME perception.${part}
             COMMAND ${CMAKE_COMMAND} -E env VAGUS_RENDER=$<TARGET_FILE:vagus_render>
                     ${VAGUS_NODE} --test --test-reporter=tap --test-name-pattern=${part} perception.test.mjs
             WORKING_DIRECTORY ${CMAKE_CURRENT_LIST_DIR})
    # Alone: each renders and then runs a network on the CPU.
    set_tests_properties(perception.${part} PROPERTIES LABELS perception TIMEOUT 900 RUN_SERIAL TRUE
                         SKIP_REGULAR_EXPRESSION "# SKIP npm ci")
  endforeach()
else()
  add_test(NAME perception.bundles COMMAND ${CMAKE_COMMAND} -E echo "skipped: node or vagus-render not found")
  set_tests_properties(perception.bundles PROPERTIES LABELS perception SKIP_REGULAR_EXPRESSION "skipped: node")
endif()
