# tests/security: one test per attack class of docs/SECURITY.md, against the real vagusd and
# its libraries; run in both trees (scripts/test.sh). Attacks that need GL are in gl_security.
if(TARGET test_security)
  vagus_test_runs_daemon(test_security)
  target_link_libraries(test_security PRIVATE vagus_http nlohmann_json::nlohmann_json)
  # loaders_test.cpp runs the real vagus-render on hostile character files.
  add_dependencies(test_security vagus_render)
endif()
