# tests/cli: the shared command-line conventions (vagus/cli.h) and the three programs' use of
# them (--help, --version, errors), run as a user runs them.
if(TARGET test_cli)
  vagus_test_runs_daemon(test_cli)
  target_link_libraries(test_cli PRIVATE vagus_cli)
  add_dependencies(test_cli vagus_render vagus_character)
endif()
