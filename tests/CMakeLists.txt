# One GoogleTest executable per folder (tests/<module>/*.cpp -> test_<module>), discovered by
# ctest, labelled with the folder's name (scripts/test.sh skips label `gl` in the sanitizer
# tree). A folder may add further ctest entries (schema validation, shader lint, integration
# runs) in its own extra.cmake.
include(GoogleTest)

# A test binary that starts the real vagusd and vagus-send (tests/server/daemon_process.h):
# built after them, told where they are and where the examples lie.
function(vagus_test_runs_daemon target)
  add_dependencies(${target} vagusd vagus-send)
  target_include_directories(${target} PRIVATE ${CMAKE_SOURCE_DIR}/tests/server)
  target_link_libraries(${target} PRIVATE pugixml::pugixml)  # daemon_process.h reads feedback
  target_compile_definitions(${target} PRIVATE
    VAGUSD_PATH="$<TARGET_FILE:vagusd>"
    VAGUS_SEND_PATH="$<TARGET_FILE:vagus-send>"
    VAGUS_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/examples")
endfunction()

# The test-avatar generator (support/avatar_fixture.h): skinned glTF figures made in code for
# the avatar tests and bench_avatar. tinygltf's implementation is compiled into vagus_renderer.
add_library(vagus_avatar_fixture STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/avatar_fixture.cpp)
target_include_directories(vagus_avatar_fixture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(vagus_avatar_fixture PUBLIC glm::glm PRIVATE vagus_renderer vagus_image)
vagus_target_defaults(vagus_avatar_fixture)

# What each test binary links: the module its folder tests, and only what those tests drive it
# with besides (a test of the parser does not link the renderer). A folder with sources and no
# entry here stops the configure, so that a new one chooses.
set(VAGUS_TEST_LINKS_avatar vagus_renderer vagus_avatar_fixture)
set(VAGUS_TEST_LINKS_bml vagus_realizer)
set(VAGUS_TEST_LINKS_broker NONE)  # runs vagusd, ActiveMQ and python3-stomp only
set(VAGUS_TEST_LINKS_character vagus_renderer)
set(VAGUS_TEST_LINKS_cli vagus_cli vagus_server)
set(VAGUS_TEST_LINKS_expressions vagus_realizer)
set(VAGUS_TEST_LINKS_gl vagus_renderer vagus_image)
set(VAGUS_TEST_LINKS_gl_avatar vagus_renderer vagus_image vagus_avatar_fixture)
set(VAGUS_TEST_LINKS_gl_grid vagus_grid vagus_image)
set(VAGUS_TEST_LINKS_gl_oculomotor vagus_realizer vagus_renderer vagus_image)
set(VAGUS_TEST_LINKS_gl_physiology vagus_realizer vagus_renderer vagus_image)
set(VAGUS_TEST_LINKS_gl_record vagus_media)
set(VAGUS_TEST_LINKS_gl_security NONE)  # runs vagusd and vagus-render only
set(VAGUS_TEST_LINKS_grid vagus_grid)
set(VAGUS_TEST_LINKS_http vagus_http vagus_image)
set(VAGUS_TEST_LINKS_media vagus_media vagus_server_render vagus_realizer vagus_renderer)
set(VAGUS_TEST_LINKS_oculomotor vagus_realizer)
set(VAGUS_TEST_LINKS_outputs vagus_outputs vagus_http)
set(VAGUS_TEST_LINKS_physiology vagus_realizer)
set(VAGUS_TEST_LINKS_render_output vagus_renderer vagus_image)
set(VAGUS_TEST_LINKS_scheduler vagus_realizer)
set(VAGUS_TEST_LINKS_security vagus_server vagus_http vagus_realizer)
set(VAGUS_TEST_LINKS_server vagus_server vagus_realizer)
set(VAGUS_TEST_LINKS_speech vagus_realizer)
set(VAGUS_TEST_LINKS_speech_wiring vagus_realizer)
set(VAGUS_TEST_LINKS_stomp vagus_stomp vagus_server vagus_realizer)
set(VAGUS_TEST_LINKS_tension vagus_renderer)

file(GLOB VAGUS_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${VAGUS_TEST_DIRS})
  if(NOT IS_DIRECTORY ${dir})
    continue()
  endif()
  get_filename_component(module ${dir} NAME)
  if(module STREQUAL "fuzz")  # libFuzzer targets, not GoogleTest: the root adds them (VAGUS_FUZZ)
    continue()
  endif()
  if(module STREQUAL "support")  # shared headers and vagus_avatar_fixture (above)
    continue()
  endif()
  if(NOT VAGUS_BUILD_GL_TESTS AND module MATCHES "^gl")
    continue()
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(sources)
    if(NOT DEFINED VAGUS_TEST_LINKS_${module})
      message(FATAL_ERROR "tests/${module}: say what test_${module} links "
                          "(VAGUS_TEST_LINKS_${module} in tests/CMakeLists.txt)")
    endif()
    add_executable(test_${module} ${sources})
    set(links ${VAGUS_TEST_LINKS_${module}})
    list(REMOVE_ITEM links NONE)
    target_link_libraries(test_${module} PRIVATE ${links}
                          GTest::gtest GTest::gtest_main GTest::gmock Threads::Threads)
    target_include_directories(test_${module} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    vagus_target_defaults(test_${module})
    gtest_discover_tests(test_${module} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                         PROPERTIES LABELS ${module} DISCOVERY_TIMEOUT 60)
  endif()
  if(EXISTS ${dir}/extra.cmake)
    include(${dir}/extra.cmake)
  endif()
endforeach()
