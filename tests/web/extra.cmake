# The control panel (clients/web): unit tests of its pure modules (node only) and the browser
# test (real vagusd, Debian's headless chromium through playwright-core; tests/web/package.json,
# installed with `npm ci` in tests/web). Label `web`. The browser test renders through GL:
# leave `web` out of the sanitizer tree's labels.
find_program(VAGUS_NODE node)
if(VAGUS_NODE)
  execute_process(COMMAND ${VAGUS_NODE} --version OUTPUT_VARIABLE VAGUS_NODE_VERSION
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  string(REGEX MATCH "^v([0-9]+)" _ "${VAGUS_NODE_VERSION}")
  if(CMAKE_MATCH_1 AND CMAKE_MATCH_1 LESS 20)
    set(VAGUS_NODE_TOO_OLD ON)  # playwright-core needs Node.js 20
  endif()
endif()
if(VAGUS_NODE AND VAGUS_NODE_TOO_OLD)
  add_test(NAME web.panel COMMAND ${CMAKE_COMMAND} -E echo
           "skipped: node ${VAGUS_NODE_VERSION} is older than the 20 that playwright-core needs")
  set_tests_properties(web.panel PROPERTIES LABELS web SKIP_REGULAR_EXPRESSION "skipped: node")
  add_test(NAME web.unit COMMAND ${VAGUS_NODE} --test unit.test.mjs
           WORKING_DIRECTORY ${CMAKE_CURRENT_LIST_DIR})
  set_tests_properties(web.unit PROPERTIES LABELS web TIMEOUT 60)
elseif(VAGUS_NODE)
  add_test(NAME web.unit
           COMMAND ${VAGUS_NODE} --test unit.test.mjs
           WORKING_DIRECTORY ${CMAKE_CURRENT_LIST_DIR})
  set_tests_properties(web.unit PROPERTIES LABELS web TIMEOUT 60)
  if(TARGET vagusd)
    # Skipped (not failed) without chromium: the test says so on a "# SKIP" line.
    add_test(NAME web.panel
             COMMAND ${CMAKE_COMMAND} -E env VAGUSD=$<TARGET_FILE:vagusd>
                     ${VAGUS_NODE} --test --test-reporter=tap panel.test.mjs
             WORKING_DIRECTORY ${CMAKE_CURRENT_LIST_DIR})
    # Alone: it drives a browser, a daemon and a renderer against wall-clock waits.
    set_tests_properties(web.panel PROPERTIES LABELS web TIMEOUT 240 RUN_SERIAL TRUE
                         SKIP_REGULAR_EXPRESSION "# SKIP chromium not found")
  endif()
else()
  add_test(NAME web.panel COMMAND ${CMAKE_COMMAND} -E echo "skipped: node not found (apt-get install nodejs npm)")
  set_tests_properties(web.panel PROPERTIES LABELS web SKIP_REGULAR_EXPRESSION "skipped: node not found")
endif()
