# tests/gl_security: the attacks of docs/SECURITY.md that need live rendering (stills,
# recordings); optimised tree only, like every gl* folder.
if(TARGET test_gl_security)
  vagus_test_runs_daemon(test_gl_security)
  target_link_libraries(test_gl_security PRIVATE vagus_http nlohmann_json::nlohmann_json)
endif()
