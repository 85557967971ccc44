# vagus-send: the command-line BML client (clients/cpp/).
add_executable(vagus-send ${CMAKE_CURRENT_SOURCE_DIR}/cpp/vagus_send.cpp)
target_link_libraries(vagus-send PRIVATE vagus_server vagus_cli pugixml::pugixml)
vagus_target_defaults(vagus-send)
