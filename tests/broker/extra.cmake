# tests/broker: the live ActiveMQ test runs the real vagusd and the example client.
if(TARGET test_broker)
  add_dependencies(test_broker vagusd)
  target_link_libraries(test_broker PRIVATE Boost::headers)
endif()
