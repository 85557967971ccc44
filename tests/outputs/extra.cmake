# tests/outputs: the face outputs' unit tests, and vagusd's LiveLink and VMC streams received
# by independent decoders (clients/python's vagus.outputs, Debian's oscdump).
if(TARGET test_outputs)
  vagus_test_runs_daemon(test_outputs)
  target_include_directories(test_outputs PRIVATE ${CMAKE_SOURCE_DIR}/tests/http)
endif()
