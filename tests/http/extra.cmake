# tests/http: the HTTP library's tests and the Python client's tests against the real daemon.
if(TARGET test_http)
  target_link_libraries(test_http PRIVATE vagus_http nlohmann_json::nlohmann_json)
endif()
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND AND TARGET vagusd)
  add_test(NAME python_client
           COMMAND ${Python3_EXECUTABLE} -m unittest discover -s ${CMAKE_SOURCE_DIR}/clients/python/tests -v)
  set_tests_properties(python_client PROPERTIES LABELS python TIMEOUT 120
    ENVIRONMENT "VAGUSD=$<TARGET_FILE:vagusd>;PYTHONPATH=${CMAKE_SOURCE_DIR}/clients/python")
endif()
