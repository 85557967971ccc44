# vagus_stomp: BML over a message broker (ActiveMQ's STOMP connector): the STOMP 1.2 frame
# parser and encoder (pure, fuzzed), the Asio client and the bridge to Daemon::submit;
# docs/BROKER.md.
vagus_glob_sources(STOMP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src)
add_library(vagus_stomp STATIC ${STOMP_SOURCES})
target_include_directories(vagus_stomp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vagus_stomp PUBLIC vagus_server vagus_asio PRIVATE pugixml::pugixml)
vagus_target_defaults(vagus_stomp)
