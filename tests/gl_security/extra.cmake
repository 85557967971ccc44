# tests/gl_security: the attacks of docs/SECURITY.md that need live rendering (stills,
# recordings); optimised tree only, like every gl* folder.
if(TARGET test_gl_security)
  add_dependencies(test_gl_security vagusd vagus-send)
  target_link_libraries(test_gl_security PRIVATE vagus_http nlohmann_json::nlohmann_json)
  target_include_directories(test_gl_security PRIVATE ${CMAKE_SOURCE_DIR}/tests/server)
  target_compile_definitions(test_gl_security PRIVATE
    VAGUSD_PATH="$<TARGET_FILE:vagusd>"
    VAGUS_SEND_PATH="$<TARGET_FILE:vagus-send>"
    VAGUS_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/examples")
endif()
