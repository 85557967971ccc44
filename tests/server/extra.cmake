# tests/server: the integration tests start the real vagusd and vagus-send binaries.
if(TARGET test_server)
  vagus_test_runs_daemon(test_server)
  # The avatar-pack test makes its pack with vagus-character import.
  add_dependencies(test_server vagus_character)
endif()

# Every recorded example that holds one document is valid against the BML schema.
# Files that hold a stream of several documents (sequence.bml) or that are meant to be
# refused (warnings.bml) are exercised by the integration tests instead.
find_program(VAGUS_SERVER_XMLLINT xmllint)
if(VAGUS_SERVER_XMLLINT)
  file(GLOB VAGUS_RECORDED_EXAMPLES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/examples/*.bml)
  foreach(example ${VAGUS_RECORDED_EXAMPLES})
    file(READ ${example} text)
    string(REGEX MATCHALL "<bml[ \t\r\n/>]" roots "${text}")
    list(LENGTH roots count)
    if(count EQUAL 1)
      get_filename_component(name ${example} NAME_WE)
      add_test(NAME examples.schema.${name}
               COMMAND ${VAGUS_SERVER_XMLLINT} --noout --schema
                       ${CMAKE_SOURCE_DIR}/bml_schema/bml-1.0.xsd ${example})
      set_tests_properties(examples.schema.${name} PROPERTIES LABELS server)
    endif()
  endforeach()
endif()

# Live rendering in vagusd (tests/server/render/): the daemon with its renderer on, stills,
# the window backend under Xvfb. GL tests: label `gl`, and not built where
# VAGUS_BUILD_GL_TESTS is off (the sanitizer tree).
file(GLOB VAGUS_SERVER_RENDER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/render/*.cpp)
if(VAGUS_BUILD_GL_TESTS AND VAGUS_SERVER_RENDER_TESTS AND TARGET vagus_server_render)
  add_executable(test_server_render ${VAGUS_SERVER_RENDER_TESTS})
  target_link_libraries(test_server_render PRIVATE vagus_server_render GTest::gtest
                        GTest::gtest_main Threads::Threads)
  vagus_test_runs_daemon(test_server_render)
  vagus_target_defaults(test_server_render)
  gtest_discover_tests(test_server_render WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                       PROPERTIES LABELS gl DISCOVERY_TIMEOUT 60)
endif()

# The README's first command, end to end against this build (no setup, no rebuild). It renders
# through Mesa, whose allocations LeakSanitizer reports at exit, so it is a GL test.
if(VAGUS_BUILD_GL_TESTS AND TARGET vagusd AND TARGET vagus-send)
  add_test(NAME server.demo_script
           COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/demo.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(server.demo_script PROPERTIES
    LABELS "gl;demo" TIMEOUT 180
    ENVIRONMENT "VAGUS_SKIP_BUILD=1;VAGUS_DEMO_OUT=${CMAKE_BINARY_DIR}/demo-out")
endif()
