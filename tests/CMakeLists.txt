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
  target_compile_definitions(${target} PRIVATE
    VAGUSD_PATH="$<TARGET_FILE:vagusd>"
    VAGUS_SEND_PATH="$<TARGET_FILE:vagus-send>"
    VAGUS_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/examples")
endfunction()

file(GLOB VAGUS_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${VAGUS_TEST_DIRS})
  if(NOT IS_DIRECTORY ${dir})
    continue()
  endif()
  get_filename_component(module ${dir} NAME)
  if(module STREQUAL "fuzz")  # libFuzzer targets, not GoogleTest: the root adds them (VAGUS_FUZZ)
    continue()
  endif()
  if(NOT VAGUS_BUILD_GL_TESTS AND module MATCHES "^gl")
    continue()
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(sources)
    add_executable(test_${module} ${sources})
    target_link_libraries(test_${module} PRIVATE vagus_realizer vagus_renderer
                          GTest::gtest GTest::gtest_main GTest::gmock Threads::Threads)
    if(TARGET vagus_server)
      target_link_libraries(test_${module} PRIVATE vagus_server)
    endif()
    target_include_directories(test_${module} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    vagus_target_defaults(test_${module})
    gtest_discover_tests(test_${module} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                         PROPERTIES LABELS ${module} DISCOVERY_TIMEOUT 60)
  endif()
  if(EXISTS ${dir}/extra.cmake)
    include(${dir}/extra.cmake)
  endif()
endforeach()
